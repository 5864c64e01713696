#pragma once
// The moves a stage node runs at once: one per part of its devices ("stage",
// and on a node with a manipulator "arm", "jaws" and "wrist"), each with the
// client that started it. That client is the one the watchdog listens to: any
// request of its keeps its moves alive, and a move whose client is silent for
// longer than the watchdog's time is reported once, for the node to stop.
#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "multiscope/net/protocol.h"

namespace multiscope::nodes {

struct ActiveMotion {
  std::string command_id, client;
  // The move's completion once it has ended; nothing while it runs.
  std::function<std::optional<net::pb::MoveCompletion>()> poll;
  std::chrono::steady_clock::time_point last_heard{};
  bool watchdog_fired = false;
};

struct SilentMotion {
  std::string part, client, command_id;
  double silent_ms = 0;
};

class ActiveMotions {
 public:
  using Clock = std::chrono::steady_clock;
  // Starts `part`'s move (the caller collected the one it supersedes first).
  void start(const std::string& part, ActiveMotion m, Clock::time_point now);
  // A request from `client`: its moves are alive.
  void heard(const std::string& client, Clock::time_point now);
  // The moves that have ended since the last call, removed from the running ones.
  std::vector<net::pb::MoveCompletion> collect();
  // The running move started by command `command_id`, if any.
  const ActiveMotion* running(const std::string& command_id) const;
  // The running moves whose client has been silent longer than `timeout_ms`,
  // each reported once.
  std::vector<SilentMotion> newly_silent(Clock::time_point now, double timeout_ms);
  bool empty() const { return by_part_.empty(); }

 private:
  std::map<std::string, ActiveMotion> by_part_;
};

}  // namespace multiscope::nodes
