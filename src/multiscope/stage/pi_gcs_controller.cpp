#include "multiscope/stage/pi_gcs_controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "multiscope/stage/pi_gcs_reply.h"

namespace multiscope::stage {

namespace {

constexpr int kMaxReplyLines = 64;
constexpr const char* kAxisNames[] = {"x", "y", "z"};
constexpr char kStopAll = 0x18;       // #24
constexpr char kMotionStatus = 0x05;  // #5

// "#5" for the single-byte commands, the text for the others.
std::string shown(const std::string& cmd) {
  if (cmd.size() != 1) return cmd;
  std::string out(1, '#');
  out += std::to_string(int(cmd[0]));
  return out;
}

std::string units_text(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.6f", v);  // 1 nm in mm: moves are never rounded to um
  return b;
}

}  // namespace

PiGcsController::PiGcsController(const StageUri& uri)
    : uri_(uri),
      um_per_unit_(uri.um_per_unit),
      origin_um_(uri.origin_um),
      port_(uri.port, uri.reply_timeout_s, "pi-gcs") {}

std::vector<std::string> PiGcsController::query(Port::Session& s, const std::string& cmd) {
  std::vector<std::string> lines;
  try {
    s.send(cmd.size() == 1 ? cmd : cmd + "\n");
    lines.push_back(s.read_line(shown(cmd)));
    while (gcs_line_continues(lines.back())) {
      if (int(lines.size()) >= kMaxReplyLines)
        throw GarbledReply(port_.name() + ": garbled reply to '" + cmd + "': more than 64 lines");
      lines.push_back(s.read_line(shown(cmd)));
    }
  } catch (const RuntimeFailure&) {
    s.resync();  // a late or partial reply must not be read as the next one's
    throw;
  }
  return lines;
}

template <class F>
auto PiGcsController::parsed(Port::Session& s, const std::string& cmd, F parse) {
  const std::vector<std::string> lines = query(s, cmd);
  try {
    return parse(lines);
  } catch (const GarbledReply& e) {
    s.resync();
    throw GarbledReply(port_.name() + ": reply to '" + shown(cmd) + "': " + e.what());
  }
}

void PiGcsController::command(Port::Session& s, const std::string& cmd) { s.send(cmd + "\n"); }

int PiGcsController::read_error(Port::Session& s) {
  return parsed(s, "ERR?", [](const std::vector<std::string>& l) { return parse_gcs_error(l.at(0)); });
}

void PiGcsController::checked(Port::Session& s, const std::string& cmd) {
  command(s, cmd);
  const int err = read_error(s);
  if (err == 0) return;
  std::string hint;
  if (err == 5) hint = ": run `multiscope stage home` first (it switches the servo on and references the axes)";
  throw ControllerRefusal(port_.name() + ": '" + cmd + "' failed: " + pi_error_text(err) + hint);
}

std::vector<std::string> PiGcsController::mapped() const {
  std::vector<std::string> out;
  for (const auto& a : axes_)
    if (!a.empty()) out.push_back(a);
  return out;
}

std::string PiGcsController::mapped_list() const {
  std::string out;
  for (const auto& a : mapped()) out += (out.empty() ? "" : " ") + a;
  return out;
}

StagePosition PiGcsController::read_position(Port::Session& s) {
  const auto ids = mapped();
  const auto pos = parsed(s, "POS? " + mapped_list(),
                          [&](const std::vector<std::string>& l) { return parse_gcs_axis_numbers(l, ids); });
  double v[3] = {0, 0, 0};
  for (int i = 0; i < 3; ++i)
    if (!axes_[size_t(i)].empty()) v[i] = to_um(i, pos.at(axes_[size_t(i)]));
  return {v[0], v[1], v[2]};
}

ControllerInfo PiGcsController::connect() {
  auto s = port_.session();
  ControllerInfo info;
  info.driver = "pi-gcs";
  info.id = query(s, "*IDN?").at(0);
  read_error(s);  // a stale error from before this connection is not this session's
  controller_axes_ = parsed(s, "SAI?", [](const std::vector<std::string>& l) { return parse_gcs_axis_ids(l); });
  auto has = [&](const std::string& a) {
    return std::find(controller_axes_.begin(), controller_axes_.end(), a) != controller_axes_.end();
  };
  std::string all;
  for (const auto& a : controller_axes_) all += (all.empty() ? "" : ", ") + a;
  if (uri_.axes.empty()) {
    for (size_t i = 0; i < 3 && i < controller_axes_.size(); ++i) axes_[i] = controller_axes_[i];
  } else {
    for (size_t i = 0; i < uri_.axes.size(); ++i) {
      if (!has(uri_.axes[i].pi_id))
        throw InputError("stage URI '" + uri_.text + "': axes: the controller has no axis '" + uri_.axes[i].pi_id +
                         "' (it has " + all + ")");
      axes_[i] = uri_.axes[i].pi_id;
    }
  }
  const auto ids = mapped();
  const std::string list = mapped_list();
  auto flags = [&](const std::vector<std::string>& l) { return parse_gcs_axis_flags(l, ids); };
  auto numbers = [&](const std::vector<std::string>& l) { return parse_gcs_axis_numbers(l, ids); };
  const auto svo = parsed(s, "SVO? " + list, flags);
  const auto frf = parsed(s, "FRF? " + list, flags);
  const auto tmn = parsed(s, "TMN? " + list, numbers);
  const auto tmx = parsed(s, "TMX? " + list, numbers);
  const auto vel = parsed(s, "VEL? " + list, numbers);
  StageTravel& t = info.travel;
  double* lo[] = {&t.x_min_um, &t.y_min_um, &t.z_min_um};
  double* hi[] = {&t.x_max_um, &t.y_max_um, &t.z_max_um};
  double v = std::numeric_limits<double>::infinity();
  std::lock_guard<std::mutex> lock(state_mu_);
  for (int i = 0; i < 3; ++i) {
    const std::string& a = axes_[size_t(i)];
    info.axes[size_t(i)] = a;
    if (a.empty()) {
      *lo[i] = *hi[i] = 0;
      continue;
    }
    *lo[i] = std::min(to_um(i, tmn.at(a)), to_um(i, tmx.at(a)));
    *hi[i] = std::max(to_um(i, tmn.at(a)), to_um(i, tmx.at(a)));
    referenced_[size_t(i)] = frf.at(a);
    servo_[size_t(i)] = svo.at(a);
    v = std::min(v, vel.at(a));
  }
  t.max_speed_um_s = std::numeric_limits<double>::infinity();  // GCS has no one query for it: the rig's holds
  velocity_units_ = v;
  info.velocity_um_s = v * um_per_unit_;
  return info;
}

std::string PiGcsController::move_refusal(const std::array<bool, 3>& axes) {
  std::lock_guard<std::mutex> lock(state_mu_);
  for (int i = 0; i < 3; ++i) {
    if (!axes[size_t(i)] || axes_[size_t(i)].empty()) continue;
    const std::string which = std::string(kAxisNames[i]) + " (PI axis " + axes_[size_t(i)] + ")";
    if (!referenced_[size_t(i)]) return which + " is not referenced: run `multiscope stage home` first (FRF)";
    if (!servo_[size_t(i)]) return which + " has its servo off: run `multiscope stage home` first (it switches it on)";
  }
  return "";
}

std::string PiGcsController::describe_move(const StagePosition& target, const std::array<bool, 3>& axes) const {
  const double um[] = {target.x_um, target.y_um, target.z_um};
  std::string out = "MOV";
  for (int i = 0; i < 3; ++i)
    if (axes[size_t(i)] && !axes_[size_t(i)].empty())
      out += " " + axes_[size_t(i)] + " " + units_text(to_units(i, um[i]));
  return out;
}

void PiGcsController::move(const StagePosition& target, const std::array<bool, 3>& axes, double speed_um_s) {
  auto s = port_.session();
  const double vel = speed_um_s / um_per_unit_;
  bool set_vel = false;
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    set_vel = std::abs(vel - velocity_units_) > 1e-9 * std::max(1.0, vel);
  }
  if (set_vel) {
    std::string cmd = "VEL";
    for (int i = 0; i < 3; ++i)
      if (!axes_[size_t(i)].empty()) cmd += " " + axes_[size_t(i)] + " " + units_text(vel);
    checked(s, cmd);
    std::lock_guard<std::mutex> lock(state_mu_);
    velocity_units_ = vel;
  }
  checked(s, describe_move(target, axes));
}

MotionStatus PiGcsController::status(const std::array<bool, 3>& axes) {
  auto s = port_.session();
  MotionStatus st;
  st.position = read_position(s);
  const unsigned mask = parsed(s, std::string(1, kMotionStatus),
                               [](const std::vector<std::string>& l) { return parse_gcs_motion_mask(l.at(0)); });
  // Bit n of #5 is the controller's n-th axis (SAI? order).
  for (size_t n = 0; n < controller_axes_.size() && n < 32; ++n)
    if (mask & (1u << n))
      for (const auto& a : axes_)
        if (a == controller_axes_[n]) st.moving = true;
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i)
    if (axes[size_t(i)] && !axes_[size_t(i)].empty()) ids.push_back(axes_[size_t(i)]);
  if (ids.empty() || st.moving) return st;
  std::string list;
  for (const auto& a : ids) list += (list.empty() ? "" : " ") + a;
  const auto ont =
      parsed(s, "ONT? " + list, [&](const std::vector<std::string>& l) { return parse_gcs_axis_flags(l, ids); });
  st.settled = std::all_of(ids.begin(), ids.end(), [&](const std::string& a) { return ont.at(a); });
  return st;
}

std::string PiGcsController::error_after_move() {
  auto s = port_.session();
  const int err = read_error(s);
  return err == 0 ? "" : pi_error_text(err);
}

std::string PiGcsController::halt() {
  auto s = port_.session();
  s.send(std::string(1, kStopAll));
  const int err = read_error(s);  // #24 sets error 10 (stopped); ERR? clears it
  return err == 0 || err == 10 ? "" : pi_error_text(err);
}

void PiGcsController::start_home() {
  auto s = port_.session();
  const std::string list = mapped_list();
  std::string svo = "SVO";
  for (const auto& a : mapped()) svo += " " + a + " 1";
  checked(s, svo);
  {
    std::lock_guard<std::mutex> lock(state_mu_);
    for (int i = 0; i < 3; ++i) servo_[size_t(i)] = !axes_[size_t(i)].empty();
  }
  checked(s, "FRF " + list);
}

std::string PiGcsController::home_result() {
  auto s = port_.session();
  const auto ids = mapped();
  auto flags = [&](const std::vector<std::string>& l) { return parse_gcs_axis_flags(l, ids); };
  const auto frf = parsed(s, "FRF? " + mapped_list(), flags);
  const auto svo = parsed(s, "SVO? " + mapped_list(), flags);
  const int err = read_error(s);
  std::string missing;
  std::lock_guard<std::mutex> lock(state_mu_);
  for (int i = 0; i < 3; ++i) {
    const std::string& a = axes_[size_t(i)];
    if (a.empty()) continue;
    referenced_[size_t(i)] = frf.at(a);
    servo_[size_t(i)] = svo.at(a);
    if (!frf.at(a)) missing += (missing.empty() ? "" : ", ") + a;
  }
  if (err != 0) return "FRF failed: " + pi_error_text(err);
  return missing.empty() ? "" : "FRF? says axis " + missing + " is still not referenced";
}

StagePosition PiGcsController::position() {
  auto s = port_.session();
  return read_position(s);
}

}  // namespace multiscope::stage
