#pragma once
// The library's two error classes (docs/errors.md). Each message names what
// failed and why, so a shell can print it as one line:
// - InputError: the user's input is bad (a file, a value, a request). Exit 2.
// - RuntimeFailure: the world failed: a device, the network, the file system,
//   a timeout, or a refusal by hardware. Exit 1.
// Anything else that escapes is a bug: "internal error", exit 3.
#include <stdexcept>
#include <string>

namespace multiscope {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

class RuntimeFailure : public std::runtime_error {
 public:
  explicit RuntimeFailure(const std::string& what) : std::runtime_error(what) {}
};

// The exit codes of the command-line tool, one per class.
inline constexpr int kExitRuntimeFailure = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitInternalError = 3;

}  // namespace multiscope
