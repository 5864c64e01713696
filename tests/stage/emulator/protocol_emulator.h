#pragma once
// One emulated controller protocol: bytes from a client in, bytes to answer
// out, on the emulator's clock. The process around it (stage_emulator.cpp)
// serves it on a pty and on TCP and reads the control channel.
#include <nlohmann/json.hpp>
#include <string>

#include "emulated_axis.h"

namespace multiscope::emulator {

class ProtocolEmulator {
 public:
  virtual ~ProtocolEmulator() = default;
  // `pending` is the client's unread input (a partial command stays in it).
  virtual std::string feed(std::string& pending, double now) = 0;
  virtual void tick(double now) = 0;
  // Position, motion, violations, counters: the control channel's `status`.
  virtual nlohmann::json status(double now) = 0;
  // What the devices sent on their own since the last call (alerts).
  virtual std::string take_alerts() { return ""; }
  Faults& faults() { return faults_; }
  // True once when a move asked for the connection to drop (fault).
  bool take_disconnect() {
    const bool d = disconnect_now_;
    disconnect_now_ = false;
    return d;
  }

 protected:
  // Junk in place of a reply while the garbage fault lasts.
  std::string maybe_garbage(const std::string& reply) {
    if (reply.empty() || faults_.garbage <= 0) return reply;
    --faults_.garbage;
    return "#&%\x7f garbage ~~ =?\n";
  }
  Faults faults_;
  bool disconnect_now_ = false;
  double disconnect_at_ = -1;  // when the running move is half-way (fault)
  long violations_ = 0;        // commands that asked for a target outside travel
  std::string last_violation_;
  long commands_ = 0;
};

}  // namespace multiscope::emulator
