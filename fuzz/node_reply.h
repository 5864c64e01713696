#pragma once
// The nodes' request handling, fed arbitrary bytes: the node must answer
// every request (it never throws) and an INTERNAL reply is a bug (an
// exception other than the two error classes reached the request server,
// docs/errors.md). Both end the run with the request's reply printed.
#include <cstdio>
#include <cstdlib>

#include "multiscope/net/protocol.h"

namespace multiscope::fuzz {

inline void check_reply(const net::pb::Reply& reply) {
  if (reply.code() == net::pb::INTERNAL) {
    std::fprintf(stderr, "INTERNAL reply to a request: %s\n", reply.reason().c_str());
    std::abort();
  }
}

}  // namespace multiscope::fuzz
