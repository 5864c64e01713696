#include "zaber_emulator.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace multiscope::emulator {

namespace {

constexpr double kSpeedUnits = 1.6384;  // maxspeed data per microstep/s

bool integer(const std::string& s, long long& v) {
  char* end = nullptr;
  v = std::strtoll(s.c_str(), &end, 10);
  return !s.empty() && end == s.c_str() + s.size();
}

bool all_digits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

std::string head(char type, int device, int axis, int id) {
  char b[32];
  if (id >= 0)
    std::snprintf(b, sizeof b, "%c%02d %d %02d", type, device, axis, id);
  else
    std::snprintf(b, sizeof b, "%c%02d %d", type, device, axis);
  return b;
}

}  // namespace

ZaberEmulator::ZaberEmulator(const ZaberConfig& c) : devices_(c.devices), per_device_(c.axes) {
  for (int d = 0; d < c.devices; ++d)
    for (int a = 0; a < c.axes; ++a) {
      const double speed = double(c.maxspeed) / kSpeedUnits;
      Axis x{EmulatedAxis(double(c.min_steps), double(c.max_steps), speed, c.settle_s,
                          double(c.start_steps[size_t(std::min(a, 2))])),
             c.maxspeed,
             c.referenced,
             "",
             1e300,
             "",
             false};
      axes_.push_back(x);
    }
}

std::string ZaberEmulator::flag(const Axis& a) const {
  if (!a.fault.empty()) return a.fault;
  if (!a.homed) return "WR";
  return "--";
}

std::string ZaberEmulator::feed(std::string& pending, double now) {
  std::string out;
  while (true) {
    if (faults_.no_reply) {
      pending.clear();
      break;
    }
    const auto nl = pending.find_first_of("\r\n");
    if (nl == std::string::npos) break;
    std::string line = pending.substr(0, nl);
    pending.erase(0, nl + 1);
    if (line.empty()) continue;  // the other half of a CR LF
    ++commands_;
    out += maybe_garbage(command(line, now));
  }
  return out;
}

std::string ZaberEmulator::command(const std::string& line, double now) {
  tick(now);
  if (line[0] != '/') return "";  // not a command: devices ignore it
  std::istringstream in(line.substr(1));
  std::vector<std::string> t;
  for (std::string w; in >> w;) t.push_back(w);
  int device = 0, axis = 0, id = -1;
  size_t i = 0;
  if (i < t.size() && all_digits(t[i])) device = std::atoi(t[i++].c_str());
  if (i < t.size() && all_digits(t[i])) axis = std::atoi(t[i++].c_str());
  if (i < t.size() && all_digits(t[i])) id = std::atoi(t[i++].c_str());
  const std::vector<std::string> c(t.begin() + long(i), t.end());
  std::string out;
  for (int d = 1; d <= devices_; ++d) {
    if (device != 0 && device != d) continue;
    bool ok = true;
    std::string data;
    const std::string busy_flag = axis_command(d, axis, c, now, ok, data);
    out += head('@', d, axis, id) + (ok ? " OK " : " RJ ") + busy_flag + " " + data + "\r\n";
  }
  return out;
}

// Runs one command on one device; returns "IDLE|BUSY FLAG".
std::string ZaberEmulator::axis_command(int d, int axis, const std::vector<std::string>& c, double now, bool& ok,
                                        std::string& data) {
  auto state = [&](std::vector<Axis*> of) {
    bool busy = false;
    std::string f = "--";
    for (Axis* a : of) {
      busy = busy || a->motion.busy(now) || a->homing;
      const std::string af = flag(*a);
      if (af[0] == 'F' || (f == "--" && af != "--")) f = af;
    }
    return std::string(busy ? "BUSY " : "IDLE ") + f;
  };
  std::vector<Axis*> scope;
  if (axis > per_device_) {
    ok = false, data = "BADAXIS";
    return "IDLE --";
  }
  for (int a = 1; a <= per_device_; ++a)
    if (axis == 0 || axis == a) scope.push_back(&at(d, a));
  std::string cmd = c.empty() ? std::string() : c[0];
  if (c.size() > 1) cmd.append(" ").append(c[1]);
  data = "0";
  auto reject = [&](const char* why) {
    ok = false, data = why;
    return state(scope);
  };
  if (c.empty()) return state(scope);
  if (cmd == "get pos" || cmd == "get limit.min" || cmd == "get limit.max" || cmd == "get maxspeed") {
    data.clear();
    for (Axis* a : scope) {
      const double v = cmd == "get pos"         ? a->motion.position()
                       : cmd == "get limit.min" ? a->motion.min()
                       : cmd == "get limit.max" ? a->motion.max()
                                                : double(a->maxspeed);
      if (!data.empty()) data.push_back(' ');
      data.append(std::to_string(std::llround(v)));
    }
    return state(scope);
  }
  if (cmd == "get device.id") return data = "50081", state(scope);
  if (cmd == "set maxspeed") {
    long long v = 0;
    if (c.size() != 3 || !integer(c[2], v) || v < 1 || v > 100 * 8192) return reject("BADDATA");
    for (Axis* a : scope) a->maxspeed = v, a->motion.set_speed(double(v) / kSpeedUnits);
    return state(scope);
  }
  if (c[0] == "warnings") {
    if (c.size() == 2 && c[1] == "clear")
      for (Axis* a : scope) a->fault.clear();
    return state(scope);
  }
  if (cmd == "stop") {
    for (Axis* a : scope) a->motion.stop(now), a->homing = false, a->stall_at = 1e300;
    return state(scope);
  }
  if (cmd == "home") {
    for (Axis* a : scope) a->motion.start(now, a->motion.min(), 0, false), a->homing = true, a->fault.clear();
    return state(scope);
  }
  if (cmd == "move abs" || cmd == "move rel") {
    long long v = 0;
    if (axis == 0) return reject("BADAXIS");
    if (c.size() != 3 || !integer(c[2], v)) return reject("BADDATA");
    Axis& a = *scope[0];
    a.stall_at = 1e300;  // a new move ends a pending stall
    const double target = cmd == "move rel" ? a.motion.target() + double(v) : double(v);
    if (!a.motion.within(target)) {
      ++violations_;
      last_violation_ = "device " + std::to_string(d) + " axis " + std::to_string(axis) + ": " + cmd + " " + c[2] +
                        " is outside [" + std::to_string(std::llround(a.motion.min())) + ", " +
                        std::to_string(std::llround(a.motion.max())) + "]";
      return reject("BADDATA");
    }
    if (!faults_.reject_reason.empty()) {
      const std::string why = faults_.reject_reason;
      faults_.reject_reason.clear();
      ok = false, data = why;
      return state(scope);
    }
    a.fault.clear();  // a new movement clears a stall
    a.motion.start(now, target, faults_.slow_settle_s, faults_.busy_forever);
    faults_.slow_settle_s = 0, faults_.busy_forever = false;
    if (!faults_.fault_flag.empty()) {
      a.stall_at = (a.motion.position() + target) / 2;
      a.stall_flag = faults_.fault_flag;
      faults_.fault_flag.clear();
    }
    if (faults_.disconnect_mid_move)
      disconnect_at_ = now + a.motion.time_to_target() / 2, faults_.disconnect_mid_move = false;
    return state(scope);
  }
  return reject("BADCOMMAND");
}

void ZaberEmulator::tick(double now) {
  for (size_t k = 0; k < axes_.size(); ++k) {
    Axis& a = axes_[k];
    const double before = a.motion.position();
    a.motion.update(now);
    const double after = a.motion.position();
    if (a.stall_at < 1e299 && (before - a.stall_at) * (after - a.stall_at) <= 0) {
      a.motion.stall(now);
      a.fault = a.stall_flag;
      a.stall_at = 1e300;
      alerts_ += head('!', int(k) / per_device_ + 1, int(k) % per_device_ + 1, -1) + " IDLE " + a.fault + "\r\n";
    }
    if (a.homing && !a.motion.moving()) a.homing = false, a.homed = true;
  }
  if (disconnect_at_ >= 0 && now >= disconnect_at_) disconnect_now_ = true, disconnect_at_ = -1;
}

std::string ZaberEmulator::take_alerts() {
  std::string out;
  out.swap(alerts_);
  return out;
}

nlohmann::json ZaberEmulator::status(double now) {
  tick(now);
  nlohmann::json axes = nlohmann::json::array();
  bool settled = true, moving = false;
  double worst = 0;
  for (size_t k = 0; k < axes_.size(); ++k) {
    const Axis& a = axes_[k];
    axes.push_back({{"device", int(k) / per_device_ + 1},
                    {"axis", int(k) % per_device_ + 1},
                    {"position", std::llround(a.motion.position())},
                    {"target", std::llround(a.motion.target())},
                    {"on_target", a.motion.on_target(now)},
                    {"flag", flag(a)}});
    settled = settled && a.motion.on_target(now) && !a.homing;
    moving = moving || a.motion.moving();
    worst = std::max(worst, a.motion.worst_excursion());
  }
  return {{"protocol", "zaber"},       {"axes", axes},
          {"settled", settled},        {"moving", moving},
          {"violations", violations_}, {"last_violation", last_violation_},
          {"worst_excursion", worst},  {"commands", commands_}};
}

}  // namespace multiscope::emulator
