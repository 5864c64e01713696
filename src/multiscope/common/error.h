#pragma once
// One exception type for bad input anywhere in the library: the message names
// the input and what is wrong with it, so a shell can print it as one line.
#include <stdexcept>
#include <string>

namespace multiscope {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace multiscope
