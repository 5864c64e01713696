#include "multiscope/nodes/relayed_master.h"

#include <cmath>
#include <cstdio>

namespace multiscope::nodes {

namespace {
std::string deflection_refusal(const char* axis, double v) {
  if (std::isfinite(v) && std::abs(v) <= 1) return "";
  char why[120];
  std::snprintf(why, sizeof why, "master input: %s %g is not a deflection in [-1, 1]", axis, v);
  return why;
}
}  // namespace

std::string RelayedMaster::offer(const net::pb::MasterInput& in, bool* ignored) {
  if (ignored) *ignored = false;
  for (const auto& [axis, v] : {std::pair{"vx", in.vx()}, {"vy", in.vy()}, {"vz", in.vz()}})
    if (std::string why = deflection_refusal(axis, v); !why.empty()) return why;
  MasterTarget target = MasterTarget::stage;
  if (in.device() == "arm") {
    if (!limits_.arm) return "master input: device arm: this rig has no manipulator";
    target = MasterTarget::arm;
  } else if (!in.device().empty() && in.device() != "stage") {
    return "master input: device '" + in.device() + "' is not stage or arm";
  }
  if (!(in.scale_um_s() > 0 && in.scale_um_s() <= limits_.max_scale_um_s)) {
    char why[160];
    std::snprintf(why, sizeof why, "master input: scale_um_s %g is not in (0, %g] (the devices' top speed)",
                  in.scale_um_s(), limits_.max_scale_um_s);
    return why;
  }
  if (in.seq() <= last_seq_ && last_seq_ != 0) {
    if (ignored) *ignored = true;
    return "";
  }
  last_seq_ = in.seq();
  source_ = in.source().substr(0, 120);
  MasterSample s;
  s.velocity_mm_s = {in.vx(), in.vy(), in.vz()};
  s.target = target;
  s.scale_um_per_mm = in.scale_um_s();
  s.dead_man = in.dead_man();
  s.take_over = in.take_over() || (pending_ && pending_->take_over);
  s.hand_back = in.hand_back() || (pending_ && pending_->hand_back);
  s.resume = in.hand_back() ? in.resume() : (pending_ ? pending_->resume : true);
  pending_ = s;
  return "";
}

std::optional<MasterSample> RelayedMaster::poll() {
  std::optional<MasterSample> s = std::move(pending_);
  pending_.reset();
  return s;
}

}  // namespace multiscope::nodes
