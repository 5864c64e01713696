#pragma once
// A CURVE key as text: 40 characters of the Z85 alphabet (ZeroMQ RFC 32).
// The one check of that form, for the rig's reader and the network's keys.
#include <string>

namespace multiscope {

bool is_z85_key(const std::string& text);
// InputError "<what>: expected a CURVE key of 40 Z85 characters" otherwise.
void check_z85_key(const std::string& text, const std::string& what);

}  // namespace multiscope
