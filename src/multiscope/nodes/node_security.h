#pragma once
// The keys a node and its clients use, from the rig's `network.security`.
// A rig without keys (the presets) gets them made once in the node's state
// folder: a server pair `keys/stage.key` and one local client pair
// `keys/client.key` that the node authorises, so that nodes and clients on
// one machine work out of the box and still talk CURVE.
#include <set>
#include <string>

#include "multiscope/net/curve_keys.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::nodes {

struct ServerSecurity {
  net::KeyPair server_keys;
  std::set<std::string> authorised_client_keys;
  bool authenticate_telemetry = false;
  std::string source;  // where the keys came from, for the start-up line
};

struct ClientSecurity {
  net::KeyPair client_keys;
  std::string server_public_z85;
};

ServerSecurity server_security(const rig::NetworkSecurity& security, const std::string& state_dir);
ClientSecurity client_security(const rig::NetworkSecurity& security, const std::string& state_dir);

}  // namespace multiscope::nodes
