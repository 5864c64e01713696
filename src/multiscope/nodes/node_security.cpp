#include "multiscope/nodes/node_security.h"

#include <filesystem>

#include "multiscope/common/error.h"

namespace multiscope::nodes {

namespace {
std::filesystem::path keys_dir(const std::string& state_dir) { return std::filesystem::path(state_dir) / "keys"; }

net::KeyPair load_or_make(const std::filesystem::path& dir, const std::string& name) {
  const auto file = dir / (name + ".key");
  if (std::filesystem::exists(file)) return net::load_key_file(file.string());
  net::KeyPair k = net::make_key_pair();
  net::save_key_files(k, dir.string(), name);
  return k;
}
}  // namespace

ServerSecurity server_security(const rig::NetworkSecurity& s, const std::string& state_dir) {
  ServerSecurity out;
  out.authenticate_telemetry = s.authenticate_telemetry;
  if (!s.server_secret_key_file.empty()) {
    out.server_keys = net::load_key_file(s.server_secret_key_file);
    if (out.server_keys.secret_z85.empty())
      throw InputError(s.server_secret_key_file + ": holds no secret key (a .pub file?)");
    if (!s.server_public_key.empty() && s.server_public_key != out.server_keys.public_z85)
      throw InputError("network.security.server_public_key: is not the public key of " + s.server_secret_key_file);
    out.authorised_client_keys.insert(s.authorized_client_keys.begin(), s.authorized_client_keys.end());
    out.source = s.server_secret_key_file;
    return out;
  }
  if (s.configured())
    throw InputError("network.security.server_secret_key_file: missing (the node needs its secret key)");
  const auto dir = keys_dir(state_dir);
  out.server_keys = load_or_make(dir, "stage");
  out.authorised_client_keys.insert(load_or_make(dir, "client").public_z85);
  out.authorised_client_keys.insert(s.authorized_client_keys.begin(), s.authorized_client_keys.end());
  out.source = dir.string();
  return out;
}

ClientSecurity client_security(const rig::NetworkSecurity& s, const std::string& state_dir) {
  ClientSecurity out;
  if (s.configured()) {
    if (s.client_secret_key_file.empty())
      throw InputError("network.security.client_secret_key_file: missing (clients need a key pair)");
    out.client_keys = net::load_key_file(s.client_secret_key_file);
    if (out.client_keys.secret_z85.empty())
      throw InputError(s.client_secret_key_file + ": holds no secret key (a .pub file?)");
    out.server_public_z85 = s.server_public_key;
    if (out.server_public_z85.empty()) out.server_public_z85 = net::load_key_file(s.server_secret_key_file).public_z85;
    return out;
  }
  const auto dir = keys_dir(state_dir);
  if (!std::filesystem::exists(dir / "client.key") || !std::filesystem::exists(dir / "stage.pub"))
    throw InputError(dir.string() + ": no node keys here (start the stage node with this state folder first)");
  out.client_keys = net::load_key_file((dir / "client.key").string());
  out.server_public_z85 = net::load_key_file((dir / "stage.pub").string()).public_z85;
  return out;
}

}  // namespace multiscope::nodes
