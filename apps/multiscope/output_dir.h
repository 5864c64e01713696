#pragma once
// The folder a command writes its files into (`--out`), made when missing.
#include <filesystem>
#include <string>

namespace multiscope::cli {

// A path that names a file, or lies under one, is the user's mistake
// (InputError); a folder the file system refuses to make (permissions, a full
// or read-only disk) is a RuntimeFailure. `option` names the flag in the message.
std::filesystem::path make_output_dir(const std::string& path, const std::string& option = "--out");

}  // namespace multiscope::cli
