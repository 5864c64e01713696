#include "output_dir.h"

#include <system_error>

#include "multiscope/common/error.h"

namespace multiscope::cli {

std::filesystem::path make_output_dir(const std::string& path, const std::string& option) {
  const std::filesystem::path dir(path);
  const std::string what = option + " " + path;
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw InputError(what + ": exists and is not a directory");
  std::filesystem::create_directories(dir, ec);
  if (ec == std::errc::not_a_directory || ec == std::errc::file_exists)
    throw InputError(what + ": lies under a file, not a directory");
  if (ec || !std::filesystem::is_directory(dir, ec))
    throw RuntimeFailure(what + ": cannot create the directory: " + (ec ? ec.message() : "it is not there"));
  return dir;
}

}  // namespace multiscope::cli
