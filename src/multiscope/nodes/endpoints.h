#pragma once
// Endpoints as a node binds them and as a client connects to them.
#include <string>

namespace multiscope::nodes {

// A bind address ("tcp://0.0.0.0:5561", "tcp://*:5561") as a client on the
// same machine connects to it ("tcp://127.0.0.1:5561"); others unchanged.
inline std::string local_connect_endpoint(const std::string& bound) {
  for (const std::string any : {"tcp://0.0.0.0:", "tcp://*:"})
    if (bound.rfind(any, 0) == 0) return "tcp://127.0.0.1:" + bound.substr(any.size());
  return bound;
}

}  // namespace multiscope::nodes
