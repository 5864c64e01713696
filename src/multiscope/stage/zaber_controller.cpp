#include "multiscope/stage/zaber_controller.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>

namespace multiscope::stage {

namespace {

constexpr const char* kAxisNames[] = {"x", "y", "z"};
constexpr double kSpeedUnitsPerStepPerS = 1.6384;  // Zaber's speed data: microsteps/s times this
constexpr long long kSettledSteps = 2;             // at the target within this many microsteps

bool parse_ll(const std::string& s, long long& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtoll(s.c_str(), &end, 10);
  return errno == 0 && end == s.c_str() + s.size();
}

}  // namespace

ZaberController::ZaberController(const StageUri& uri)
    : uri_(uri),
      um_per_step_(uri.um_per_step),
      origin_um_(uri.origin_um),
      port_(uri.port, uri.reply_timeout_s, "zaber") {
  if (uri.axes.empty()) {
    // Micro-Manager's default too: one two-axis controller (device 1, axes 1 and 2), no z.
    axes_[0].zaber_device = 1, axes_[0].zaber_axis = 1;
    axes_[1].zaber_device = 1, axes_[1].zaber_axis = 2;
  } else {
    for (size_t i = 0; i < uri.axes.size(); ++i) axes_[i] = uri.axes[i];
  }
}

std::string ZaberController::axis_name(int i) const {
  return std::string(kAxisNames[i]) + " (zaber " + axes_[size_t(i)].describe() + ")";
}

long long ZaberController::to_steps(int i, double um) const {
  return std::llround((um + origin_um_[size_t(i)]) / um_per_step_);
}

ZaberMessage ZaberController::exchange(Port::Session& s, int i, const std::string& command) {
  return exchange_to(s, axes_[size_t(i)].zaber_device, axes_[size_t(i)].zaber_axis, command);
}

ZaberMessage ZaberController::exchange_to(Port::Session& s, int device, int axis, const std::string& command) {
  const int id = next_id_;
  next_id_ = (next_id_ + 1) % 100;
  const std::string line = format_zaber_command(device, axis, id, command);
  const std::string what = line.substr(0, line.size() - 1);
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(port_.reply_timeout_s()));
  try {
    s.send(line);
    while (true) {
      const double left_s = std::chrono::duration<double>(deadline - Clock::now()).count();
      if (left_s <= 0)
        throw RuntimeFailure(port_.name() + ": no reply to '" + what + "' within " +
                             std::to_string(port_.reply_timeout_s()) + " s");
      ZaberMessage m;
      try {
        m = parse_zaber_message(s.read_line(what, left_s));
      } catch (const GarbledReply& e) {
        throw GarbledReply(port_.name() + ": reply to '" + what + "': " + e.what());
      }
      if (m.type == '!') {
        // An alert: the device speaks on its own (a move ended, a fault).
        for (int k = 0; k < 3; ++k)
          if (mapped(k) && axes_[size_t(k)].zaber_device == m.device && axes_[size_t(k)].zaber_axis == m.axis &&
              zaber_flag_is_fault(m.flag)) {
            std::lock_guard<std::mutex> lock(state_mu_);
            alerts_[size_t(k)] = m.flag;
          }
        continue;
      }
      if (m.type == '#') continue;                                                      // info that belongs to a reply
      if (m.device != device || m.axis != axis || (m.id >= 0 && m.id != id)) continue;  // stale
      return m;
    }
  } catch (const RuntimeFailure&) {
    s.resync();
    throw;
  }
}

ZaberMessage ZaberController::accepted(Port::Session& s, int i, const std::string& command) {
  const ZaberMessage m = exchange(s, i, command);
  if (!m.ok)
    throw ControllerRefusal(port_.name() + ": " + axis_name(i) + " rejected '" + command +
                            "': " + zaber_rejection_text(m.data));
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    flags_[size_t(i)] = m.flag;
  }
  return m;
}

long long ZaberController::number(Port::Session& s, int i, const std::string& command) {
  const ZaberMessage m = accepted(s, i, command);
  long long v = 0;
  if (!parse_ll(m.data, v)) {
    s.resync();
    throw GarbledReply(port_.name() + ": reply to '" + command + "' from " + axis_name(i) + ": '" + m.data +
                       "' is not a whole number");
  }
  return v;
}

ControllerInfo ZaberController::connect() {
  auto s = port_.session();
  ControllerInfo info;
  info.driver = "zaber";
  StageTravel& t = info.travel;
  double* lo[] = {&t.x_min_um, &t.y_min_um, &t.z_min_um};
  double* hi[] = {&t.x_max_um, &t.y_max_um, &t.z_max_um};
  t.max_speed_um_s = std::numeric_limits<double>::infinity();  // maxspeed is a setting, not a limit
  double velocity = std::numeric_limits<double>::infinity();
  std::set<int> devices;
  for (int i = 0; i < 3; ++i) {
    if (!mapped(i)) {
      *lo[i] = *hi[i] = 0;
      continue;
    }
    const ControllerAxis& a = axes_[size_t(i)];
    info.axes[size_t(i)] = std::to_string(a.zaber_device) + ":" + std::to_string(a.zaber_axis);
    if (devices.insert(a.zaber_device).second) {
      const ZaberMessage m = exchange_to(s, a.zaber_device, 0, "get device.id");
      info.id += (info.id.empty() ? "" : ", ") + std::string("device ") + std::to_string(a.zaber_device) + " id " +
                 (m.ok ? m.data : "unknown");
    }
    const long long min = number(s, i, "get limit.min"), max = number(s, i, "get limit.max");
    const long long pos = number(s, i, "get pos"), speed = number(s, i, "get maxspeed");
    *lo[i] = std::min(to_um(i, min), to_um(i, max));
    *hi[i] = std::max(to_um(i, min), to_um(i, max));
    std::lock_guard<std::mutex> lock(state_mu_);
    maxspeed_[size_t(i)] = speed;
    target_steps_[size_t(i)] = pos;
    velocity = std::min(velocity, double(speed) / kSpeedUnitsPerStepPerS * um_per_step_);
  }
  info.velocity_um_s = velocity;
  return info;
}

std::string ZaberController::move_refusal(const std::array<bool, 3>& axes) {
  std::lock_guard<std::mutex> lock(state_mu_);
  for (int i = 0; i < 3; ++i) {
    if (!axes[size_t(i)] || !mapped(i)) continue;
    const std::string& f = flags_[size_t(i)];
    if (f == "WR" || f == "WH")
      return axis_name(i) + " has no reference position (" + zaber_flag_text(f) +
             "): run `multiscope stage home` first";
  }
  return "";
}

std::string ZaberController::describe_move(const StagePosition& target, const std::array<bool, 3>& axes) const {
  const double um[] = {target.x_um, target.y_um, target.z_um};
  std::string out;
  for (int i = 0; i < 3; ++i) {
    if (!axes[size_t(i)] || !mapped(i)) continue;
    std::string c = format_zaber_command(axes_[size_t(i)].zaber_device, axes_[size_t(i)].zaber_axis, -1,
                                         "move abs " + std::to_string(to_steps(i, um[i])));
    c.pop_back();  // the line end
    if (!out.empty()) out += "; ";
    out += c;
  }
  return out;
}

void ZaberController::move(const StagePosition& target, const std::array<bool, 3>& axes, double speed_um_s) {
  auto s = port_.session();
  const double um[] = {target.x_um, target.y_um, target.z_um};
  const long long speed = std::max(1LL, std::llround(speed_um_s / um_per_step_ * kSpeedUnitsPerStepPerS));
  for (int i = 0; i < 3; ++i) {
    if (!axes[size_t(i)] || !mapped(i)) continue;
    bool set_speed = false;
    {
      std::lock_guard<std::mutex> lock(state_mu_);
      set_speed = maxspeed_[size_t(i)] != speed;
      alerts_[size_t(i)].clear();
    }
    if (set_speed) {
      accepted(s, i, "set maxspeed " + std::to_string(speed));
      std::lock_guard<std::mutex> lock(state_mu_);
      maxspeed_[size_t(i)] = speed;
    }
    const long long steps = to_steps(i, um[i]);
    accepted(s, i, "move abs " + std::to_string(steps));
    std::lock_guard<std::mutex> lock(state_mu_);
    target_steps_[size_t(i)] = steps;
  }
}

MotionStatus ZaberController::status(const std::array<bool, 3>& axes) {
  auto s = port_.session();
  MotionStatus st;
  double um[3] = {0, 0, 0};
  st.settled = true;
  for (int i = 0; i < 3; ++i) {
    if (!mapped(i)) continue;
    const ZaberMessage m = accepted(s, i, "get pos");
    long long steps = 0;
    if (!parse_ll(m.data, steps)) {
      s.resync();
      throw GarbledReply(port_.name() + ": reply to 'get pos' from " + axis_name(i) + ": '" + m.data +
                         "' is not a whole number");
    }
    um[i] = to_um(i, steps);
    st.moving = st.moving || m.busy;
    std::string alert;
    {
      std::lock_guard<std::mutex> lock(state_mu_);
      alert = alerts_[size_t(i)];
    }
    const std::string flag = zaber_flag_is_fault(m.flag) ? m.flag : alert;
    if (!flag.empty() && st.fault.empty()) st.fault = axis_name(i) + ": fault " + zaber_flag_text(flag);
    if (m.flag != "--" && !zaber_flag_is_fault(m.flag) && st.warning.empty())
      st.warning = axis_name(i) + ": " + zaber_flag_text(m.flag);
    if (axes[size_t(i)] && m.busy) st.settled = false;
  }
  st.position = {um[0], um[1], um[2]};
  return st;
}

std::string ZaberController::error_after_move() {
  // IDLE without a fault is not enough: a stop from elsewhere leaves it idle
  // short of the target.
  auto s = port_.session();
  for (int i = 0; i < 3; ++i) {
    if (!mapped(i)) continue;
    const long long pos = number(s, i, "get pos");
    long long target = 0;
    {
      std::lock_guard<std::mutex> lock(state_mu_);
      target = target_steps_[size_t(i)];
    }
    if (std::llabs(pos - target) > kSettledSteps)
      return axis_name(i) + " stopped at " + std::to_string(pos) + " microsteps, not at its target " +
             std::to_string(target);
  }
  return "";
}

std::string ZaberController::halt() {
  auto s = port_.session();
  std::string extra;
  for (int i = 0; i < 3; ++i) {
    if (!mapped(i)) continue;
    const ZaberMessage m = exchange(s, i, "stop");
    if (!m.ok && extra.empty()) extra = axis_name(i) + " rejected 'stop': " + zaber_rejection_text(m.data);
  }
  return extra;
}

void ZaberController::start_home() {
  auto s = port_.session();
  for (int i = 0; i < 3; ++i) {
    if (!mapped(i)) continue;
    accepted(s, i, "home");
    std::lock_guard<std::mutex> lock(state_mu_);
    alerts_[size_t(i)].clear();
  }
}

std::string ZaberController::home_result() {
  auto s = port_.session();
  for (int i = 0; i < 3; ++i) {
    if (!mapped(i)) continue;
    const long long pos = number(s, i, "get pos");
    std::lock_guard<std::mutex> lock(state_mu_);
    target_steps_[size_t(i)] = pos;
    if (flags_[size_t(i)] == "WR" || flags_[size_t(i)] == "WH")
      return axis_name(i) + " still has no reference position after home (" + zaber_flag_text(flags_[size_t(i)]) + ")";
  }
  return "";
}

StagePosition ZaberController::position() {
  auto s = port_.session();
  double um[3] = {0, 0, 0};
  for (int i = 0; i < 3; ++i)
    if (mapped(i)) um[i] = to_um(i, number(s, i, "get pos"));
  return {um[0], um[1], um[2]};
}

}  // namespace multiscope::stage
