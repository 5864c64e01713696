#pragma once
// Base64 (RFC 4648, with padding) for binary fields of JSON files.
#include <optional>
#include <string>

namespace multiscope {

std::string base64_encode(const std::string& bytes);
// Nothing on any character outside the alphabet, bad padding or bad length.
std::optional<std::string> base64_decode(const std::string& text);

}  // namespace multiscope
