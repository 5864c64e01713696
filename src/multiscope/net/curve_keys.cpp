#include "multiscope/net/curve_keys.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zmq.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "multiscope/common/error.h"

namespace multiscope::net {

bool curve_available() { return zmq_has("curve") == 1; }

KeyPair make_key_pair() {
  if (!curve_available()) throw RuntimeFailure("keys: this libzmq has no CURVE support");
  char pub[41], sec[41];
  if (zmq_curve_keypair(pub, sec) != 0)
    throw RuntimeFailure(std::string("keys: zmq_curve_keypair failed: ") + zmq_strerror(zmq_errno()));
  return {std::string(pub, 40), std::string(sec, 40)};
}

std::string public_key_of(const std::string& secret_z85) {
  check_z85_key(secret_z85, "secret key");
  char pub[41];
  if (zmq_curve_public(pub, secret_z85.c_str()) != 0) throw RuntimeFailure("secret key: zmq_curve_public failed");
  return std::string(pub, 40);
}

KeyPair load_key_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot read the key file");
  KeyPair k;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) throw InputError(path + ": expected 'public = KEY' or 'secret = KEY' lines");
    auto trim = [](std::string s) {
      const auto a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
      return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    };
    const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    if (key == "public")
      k.public_z85 = value;
    else if (key == "secret")
      k.secret_z85 = value;
    else
      throw InputError(path + ": unknown entry '" + key + "'");
  }
  if (k.public_z85.empty() && !k.secret_z85.empty()) k.public_z85 = public_key_of(k.secret_z85);
  check_z85_key(k.public_z85, path + ": public");
  if (!k.secret_z85.empty()) {
    check_z85_key(k.secret_z85, path + ": secret");
    if (public_key_of(k.secret_z85) != k.public_z85)
      throw InputError(path + ": the public key is not the secret key's");
  }
  return k;
}

KeyFiles save_key_files(const KeyPair& keys, const std::string& dir, const std::string& name) {
  check_z85_key(keys.public_z85, "public key");
  check_z85_key(keys.secret_z85, "secret key");
  if (name.empty() || name.find('/') != std::string::npos)
    throw InputError("keys --name: '" + name + "' is not a file name");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw RuntimeFailure(dir + ": cannot create the directory (" + ec.message() + ")");
  const std::string sec_path = (std::filesystem::path(dir) / (name + ".key")).string();
  const std::string pub_path = (std::filesystem::path(dir) / (name + ".pub")).string();
  {
    // Created 0600 before the secret is written, so it is never readable by others.
    const int fd = ::open(sec_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0) throw RuntimeFailure(sec_path + ": cannot open for writing");
    const std::string text = "# multiscope CURVE key pair: keep this file secret\npublic = " + keys.public_z85 +
                             "\nsecret = " + keys.secret_z85 + "\n";
    const bool ok = ::write(fd, text.data(), text.size()) == ssize_t(text.size());
    ::close(fd);
    if (!ok) throw RuntimeFailure(sec_path + ": write failed");
  }
  std::filesystem::permissions(sec_path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write, ec);
  std::ofstream p(pub_path, std::ios::trunc);
  if (!p) throw RuntimeFailure(pub_path + ": cannot open for writing");
  p << "# multiscope CURVE public key\npublic = " << keys.public_z85 << "\n";
  if (!p) throw RuntimeFailure(pub_path + ": write failed");
  return {sec_path, pub_path};
}

}  // namespace multiscope::net
