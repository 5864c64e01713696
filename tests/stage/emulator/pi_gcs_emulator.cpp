#include "pi_gcs_emulator.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace multiscope::emulator {

namespace {

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

bool number(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(v);
}

std::string fixed(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
}

}  // namespace

PiGcsEmulator::PiGcsEmulator(const PiConfig& c) : max_velocity_(c.max_velocity_mm_s) {
  for (int i = 0; i < c.axes; ++i) {
    const size_t k = size_t(std::min(i, 2));
    ids_.push_back(std::to_string(i + 1));
    axes_.emplace_back(c.min_mm[k], c.max_mm[k], c.velocity_mm_s, c.settle_s, c.start_mm[k]);
    servo_.push_back(c.referenced);
    referenced_.push_back(c.referenced);
    referencing_.push_back(false);
    velocity_.push_back(c.velocity_mm_s);
  }
}

int PiGcsEmulator::index(const std::string& id) const {
  for (size_t i = 0; i < ids_.size(); ++i)
    if (ids_[i] == id) return int(i);
  return -1;
}

std::string PiGcsEmulator::feed(std::string& pending, double now) {
  std::string out;
  while (!pending.empty()) {
    if (faults_.no_reply) {
      pending.clear();  // a controller that hangs: nothing is executed, nothing answered
      break;
    }
    const char c = pending[0];
    if (c == 0x05 || c == 0x07 || c == 0x18) {  // single-byte commands act at once
      pending.erase(0, 1);
      ++commands_;
      out += maybe_garbage(single_byte(c, now));
      continue;
    }
    const auto nl = pending.find('\n');
    if (nl == std::string::npos) break;
    std::string line = pending.substr(0, nl);
    pending.erase(0, nl + 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    ++commands_;
    out += maybe_garbage(command(line, now));
  }
  return out;
}

std::string PiGcsEmulator::single_byte(char c, double now) {
  tick(now);
  if (c == 0x18) {
    halt(now);
    return "";
  }
  if (c == 0x07) return "\xb1\n";  // ready
  unsigned mask = 0;
  for (size_t i = 0; i < axes_.size(); ++i)
    if (axes_[i].moving() || referencing_[i] || axes_[i].stuck()) mask |= 1u << i;
  char b[16];
  std::snprintf(b, sizeof b, "%x\n", mask);
  return b;
}

std::string PiGcsEmulator::axis_reply(const std::vector<int>& axes,
                                      const std::function<std::string(int)>& value) const {
  std::string out;
  for (size_t n = 0; n < axes.size(); ++n)
    out += ids_[size_t(axes[n])] + "=" + value(axes[n]) + (n + 1 < axes.size() ? " \n" : "\n");
  return out;
}

bool PiGcsEmulator::axes_of(const std::vector<std::string>& args, std::vector<int>& out) {
  out.clear();
  if (args.size() <= 1 || (args.size() == 2 && args[1] == "ALL")) {
    for (size_t i = 0; i < ids_.size(); ++i) out.push_back(int(i));
    return true;
  }
  for (size_t k = 1; k < args.size(); ++k) {
    const int i = index(args[k]);
    if (i < 0) return false;
    out.push_back(i);
  }
  return true;
}

void PiGcsEmulator::halt(double now) {
  for (size_t i = 0; i < axes_.size(); ++i) {
    axes_[i].stop(now);
    referencing_[i] = false;
  }
  late_armed_ = false;
  disconnect_at_ = -1;
  error(10);
}

std::string PiGcsEmulator::move(const std::vector<std::string>& a, bool relative, double now) {
  if (a.size() < 3 || a.size() % 2 == 0) return error(24), "";
  std::vector<std::pair<int, double>> targets;
  for (size_t k = 1; k + 1 < a.size(); k += 2) {
    const int i = index(a[k]);
    double v = 0;
    if (i < 0) return error(15), "";
    if (!number(a[k + 1], v)) return error(1), "";
    if (!servo_[size_t(i)] || !referenced_[size_t(i)]) return error(5), "";
    const double t = relative ? axes_[size_t(i)].target() + v : v;
    if (!axes_[size_t(i)].within(t)) {
      ++violations_;
      last_violation_ = a[0] + " " + a[k] + " " + a[k + 1] + " is outside [" + fixed(axes_[size_t(i)].min()) + ", " +
                        fixed(axes_[size_t(i)].max()) + "]";
      return error(7), "";
    }
    targets.emplace_back(i, t);
  }
  if (faults_.reject_error != 0) {
    error(faults_.reject_error);
    faults_.reject_error = 0;
    return "";
  }
  double longest = 0;
  for (const auto& [i, t] : targets) {
    axes_[size_t(i)].start(now, t, faults_.slow_settle_s, faults_.busy_forever);
    longest = std::max(longest, axes_[size_t(i)].time_to_target());
  }
  faults_.slow_settle_s = 0;
  faults_.busy_forever = false;
  if (faults_.late_error) late_error_ = faults_.late_error, late_armed_ = true, faults_.late_error = 0;
  if (faults_.disconnect_mid_move) disconnect_at_ = now + longest / 2, faults_.disconnect_mid_move = false;
  return "";
}

std::string PiGcsEmulator::command(const std::string& line, double now) {
  tick(now);
  const std::vector<std::string> a = words(line);
  if (a.empty()) return "";
  const std::string& c = a[0];
  std::vector<int> ax;
  if (c == "*IDN?") return "multiscope emulator, C-884 GCS 2.0 (emulated), 0, 1.0\n";
  if (c == "ERR?") {
    const int e = error_;
    error_ = 0;
    return std::to_string(e) + "\n";
  }
  if (c == "SAI?") {
    std::string out;
    for (size_t i = 0; i < ids_.size(); ++i) out += ids_[i] + (i + 1 < ids_.size() ? " \n" : "\n");
    return out;
  }
  const bool query = c.back() == '?';
  if (query && !axes_of(a, ax)) return error(15), "";
  if (c == "POS?") return axis_reply(ax, [&](int i) { return fixed(axes_[size_t(i)].position()); });
  if (c == "MOV?") return axis_reply(ax, [&](int i) { return fixed(axes_[size_t(i)].target()); });
  if (c == "TMN?") return axis_reply(ax, [&](int i) { return fixed(axes_[size_t(i)].min()); });
  if (c == "TMX?") return axis_reply(ax, [&](int i) { return fixed(axes_[size_t(i)].max()); });
  if (c == "VEL?") return axis_reply(ax, [&](int i) { return fixed(velocity_[size_t(i)]); });
  if (c == "SVO?") return axis_reply(ax, [&](int i) { return servo_[size_t(i)] ? "1" : "0"; });
  if (c == "FRF?") return axis_reply(ax, [&](int i) { return referenced_[size_t(i)] ? "1" : "0"; });
  if (c == "ONT?")
    return axis_reply(ax, [&](int i) {
      return servo_[size_t(i)] && !referencing_[size_t(i)] && axes_[size_t(i)].on_target(now) ? "1" : "0";
    });
  if (query) return error(2), "";  // an unknown query is not answered
  if (c == "MOV" || c == "MVR") return move(a, c == "MVR", now);
  if (c == "STP" || c == "HLT") return halt(now), "";
  if (c == "SVO" || c == "VEL") {
    if (a.size() < 3 || a.size() % 2 == 0) return error(24), "";
    for (size_t k = 1; k + 1 < a.size(); k += 2) {
      const int i = index(a[k]);
      double v = 0;
      if (i < 0) return error(15), "";
      if (!number(a[k + 1], v)) return error(1), "";
      if (c == "SVO") {
        if (v != 0 && v != 1) return error(17), "";
        servo_[size_t(i)] = v == 1;
        if (v == 0) axes_[size_t(i)].stop(now);
      } else {
        if (!(v > 0) || v > max_velocity_) return error(17), "";
        velocity_[size_t(i)] = v;
        axes_[size_t(i)].set_speed(v);
      }
    }
    return "";
  }
  if (c == "FRF") {
    if (!axes_of(a, ax)) return error(15), "";
    for (int i : ax)
      if (!servo_[size_t(i)]) return error(5), "";
    for (int i : ax) {
      referencing_[size_t(i)] = true;
      referenced_[size_t(i)] = false;
      axes_[size_t(i)].start(now, 0.0, 0, false);  // the reference switch is at 0 mm
    }
    return "";
  }
  return error(2), "";
}

void PiGcsEmulator::tick(double now) {
  bool all_settled = true;
  for (size_t i = 0; i < axes_.size(); ++i) {
    axes_[i].update(now);
    if (referencing_[i] && !axes_[i].moving()) referencing_[i] = false, referenced_[i] = true;
    all_settled = all_settled && axes_[i].on_target(now);
  }
  if (late_armed_ && all_settled) error(late_error_), late_armed_ = false;
  if (disconnect_at_ >= 0 && now >= disconnect_at_) disconnect_now_ = true, disconnect_at_ = -1;
}

nlohmann::json PiGcsEmulator::status(double now) {
  tick(now);
  nlohmann::json axes = nlohmann::json::array();
  bool settled = true, moving = false;
  double worst = 0;
  for (size_t i = 0; i < axes_.size(); ++i) {
    const EmulatedAxis& x = axes_[i];
    axes.push_back({{"id", ids_[i]},
                    {"position", x.position()},
                    {"target", x.target()},
                    {"on_target", x.on_target(now)},
                    {"referenced", bool(referenced_[i])},
                    {"servo", bool(servo_[i])}});
    settled = settled && x.on_target(now);
    moving = moving || x.moving();
    worst = std::max(worst, x.worst_excursion());
  }
  return {{"protocol", "pi-gcs"},      {"axes", axes},
          {"settled", settled},        {"moving", moving},
          {"violations", violations_}, {"last_violation", last_violation_},
          {"worst_excursion", worst},  {"error", error_},
          {"commands", commands_}};
}

}  // namespace multiscope::emulator
