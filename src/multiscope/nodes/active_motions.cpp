#include "multiscope/nodes/active_motions.h"

namespace multiscope::nodes {

void ActiveMotions::start(const std::string& part, ActiveMotion m, Clock::time_point now) {
  m.last_heard = now;
  m.watchdog_fired = false;
  by_part_[part] = std::move(m);
}

void ActiveMotions::heard(const std::string& client, Clock::time_point now) {
  for (auto& [part, m] : by_part_)
    if (m.client == client) m.last_heard = now;
}

std::vector<net::pb::MoveCompletion> ActiveMotions::collect() {
  std::vector<net::pb::MoveCompletion> ended;
  for (auto it = by_part_.begin(); it != by_part_.end();) {
    std::optional<net::pb::MoveCompletion> c = it->second.poll();
    if (!c) {
      ++it;
      continue;
    }
    c->set_move_command_id(it->second.command_id);
    ended.push_back(std::move(*c));
    it = by_part_.erase(it);
  }
  return ended;
}

const ActiveMotion* ActiveMotions::running(const std::string& command_id) const {
  for (const auto& [part, m] : by_part_)
    if (m.command_id == command_id) return &m;
  return nullptr;
}

std::vector<SilentMotion> ActiveMotions::newly_silent(Clock::time_point now, double timeout_ms) {
  std::vector<SilentMotion> silent;
  for (auto& [part, m] : by_part_) {
    const double ms = std::chrono::duration<double, std::milli>(now - m.last_heard).count();
    if (m.watchdog_fired || ms <= timeout_ms) continue;
    m.watchdog_fired = true;
    silent.push_back({part, m.client, m.command_id, ms});
  }
  return silent;
}

}  // namespace multiscope::nodes
