#include "multiscope/common/z85_key.h"

#include "multiscope/common/error.h"

namespace multiscope {

bool is_z85_key(const std::string& text) {
  static constexpr const char* kZ85 =
      "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
  return text.size() == 40 && text.find_first_not_of(kZ85) == std::string::npos;
}

void check_z85_key(const std::string& text, const std::string& what) {
  if (!is_z85_key(text)) throw InputError(what + ": expected a CURVE key of 40 Z85 characters");
}

}  // namespace multiscope
