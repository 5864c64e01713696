#pragma once
// CURVE key pairs as Z85 text (40 characters per key), made by libzmq, and
// the key file that holds one pair.
//
// Key file (text, written mode 0600 since it holds the secret):
//   # multiscope CURVE key pair
//   public = <40 Z85 characters>
//   secret = <40 Z85 characters>
// A public file holds only the `public = ...` line.
#include <string>

#include "multiscope/common/z85_key.h"

namespace multiscope::net {

struct KeyPair {
  std::string public_z85;
  std::string secret_z85;  // empty in a public-only file
};

// Whether this libzmq was built with CURVE (zmq_has("curve")).
bool curve_available();
KeyPair make_key_pair();
using multiscope::check_z85_key;  // common/z85_key.h: the one check of a key's form
// The public key of a secret key (both Z85).
std::string public_key_of(const std::string& secret_z85);

// Reads a key file (pair or public only); errors name the file.
KeyPair load_key_file(const std::string& path);
// Writes `NAME.key` (pair, 0600) and `NAME.pub` (public) into `dir`; returns their paths.
struct KeyFiles {
  std::string secret_file, public_file;
};
KeyFiles save_key_files(const KeyPair& keys, const std::string& dir, const std::string& name);

}  // namespace multiscope::net
