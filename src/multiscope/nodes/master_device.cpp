#include "multiscope/nodes/master_device.h"

#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <nlohmann/json.hpp>

#include "multiscope/common/error.h"

namespace multiscope::nodes {

std::vector<ScriptSegment> parse_master_script(const std::string& text, const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(what + ": not JSON: " + e.what());
  }
  if (!j.is_array()) throw InputError(what + ": a master script is a JSON array of segments");
  std::vector<ScriptSegment> out;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string where = what + ": segment " + std::to_string(i);
    const auto& s = j[i];
    if (!s.is_object()) throw InputError(where + ": not an object");
    ScriptSegment seg;
    for (const auto& [key, value] : s.items()) {
      try {
        if (key == "duration_s") {
          seg.duration_s = value.get<double>();
          if (!(seg.duration_s >= 0)) throw InputError(where + ": duration_s must be >= 0");
        } else if (key == "velocity_mm_s") {
          const auto v = value.get<std::vector<double>>();
          if (v.size() < 2 || v.size() > 3) throw InputError(where + ": velocity_mm_s needs 2 or 3 numbers");
          seg.velocity_mm_s = {v[0], v[1], v.size() > 2 ? v[2] : 0.0};
        } else if (key == "dead_man") {
          seg.dead_man = value.get<bool>();
        } else if (key == "press") {
          seg.press = value.get<std::string>();
          if (seg.press != "take_over" && seg.press != "hand_back")
            throw InputError(where + ": press '" + seg.press + "' is not take_over or hand_back");
        } else if (key == "resume") {
          seg.resume = value.get<bool>();
        } else if (key == "silent") {
          seg.silent = value.get<bool>();
        } else {
          throw InputError(where + ": unknown key '" + key + "'");
        }
      } catch (const nlohmann::json::exception&) {
        throw InputError(where + ": " + key + " has the wrong type");
      }
    }
    out.push_back(seg);
  }
  return out;
}

ScriptedMaster::ScriptedMaster(std::vector<ScriptSegment> script, std::string name)
    : script_(std::move(script)), name_(std::move(name)) {}

std::optional<MasterSample> ScriptedMaster::poll() {
  const auto now = Clock::now();
  if (!start_) start_ = now;
  const double t = std::chrono::duration<double>(now - *start_).count();
  // The segment at time t; presses of every segment started since the last poll.
  double begin = 0;
  size_t k = 0;
  for (; k < script_.size(); ++k) {
    if (t < begin + script_[k].duration_s) break;
    begin += script_[k].duration_s;
  }
  MasterSample s = state_;
  s.take_over = s.hand_back = false;
  for (; pressed_upto_ < script_.size() && pressed_upto_ <= k; ++pressed_upto_) {
    const ScriptSegment& p = script_[pressed_upto_];
    if (p.press == "take_over") s.take_over = true;
    if (p.press == "hand_back") s.hand_back = true, s.resume = p.resume;
  }
  const bool pressed = s.take_over || s.hand_back;
  if (k >= script_.size()) {
    finished_ = true;
    if (pressed) return s;  // the last presses still count
    return std::nullopt;
  }
  const ScriptSegment& seg = script_[k];
  // The pose integrates the velocity over the script's time.
  s.pose_mm += seg.velocity_mm_s * (t - pose_t_s_);
  pose_t_s_ = t;
  s.velocity_mm_s = seg.velocity_mm_s;
  s.dead_man = seg.dead_man;
  state_ = s;
  if (seg.silent && !pressed) return std::nullopt;
  return s;
}

struct KeyboardMaster::Saved {
  termios attributes{};
};

KeyboardMaster::KeyboardMaster(int fd, double hold_ms) : fd_(fd), hold_ms_(hold_ms), saved_(std::make_unique<Saved>()) {
  if (!isatty(fd_)) throw InputError("keyboard master: standard input is not a terminal");
  if (tcgetattr(fd_, &saved_->attributes) != 0)
    throw InputError("keyboard master: cannot read the terminal's settings");
  termios raw = saved_->attributes;
  raw.c_lflag &= ~tcflag_t(ICANON | ECHO);
  raw.c_cc[VMIN] = 0;  // reads return at once, with what there is
  raw.c_cc[VTIME] = 0;
  tcsetattr(fd_, TCSANOW, &raw);
  restored_ = false;
}

KeyboardMaster::~KeyboardMaster() {
  if (!restored_) tcsetattr(fd_, TCSANOW, &saved_->attributes);
}

std::optional<MasterSample> KeyboardMaster::poll() {
  char buf[64];
  ssize_t n;
  while ((n = read(fd_, buf, sizeof buf)) > 0) pending_.append(buf, size_t(n));
  const auto now = Clock::now();
  std::optional<MasterSample> got;
  auto key = [&](cv::Point3d v) {
    MasterSample s;
    s.velocity_mm_s = v;
    s.dead_man = true;  // holding a key is holding the enabling button
    got = s;
  };
  bool take = false, hand = false, quit = false, stop = false;
  while (!pending_.empty()) {
    const char c = pending_[0];
    if (c == '\x1b') {  // an arrow: ESC [ A..D
      if (pending_.size() < 3) break;
      const char d = pending_[2];
      if (d == 'A') key({0, -1, 0});
      if (d == 'B') key({0, 1, 0});
      if (d == 'C') key({1, 0, 0});
      if (d == 'D') key({-1, 0, 0});
      pending_.erase(0, 3);
      continue;
    }
    pending_.erase(0, 1);
    switch (c) {
      case 'w':
        key({0, -1, 0});
        break;
      case 's':
        key({0, 1, 0});
        break;
      case 'd':
        key({1, 0, 0});
        break;
      case 'a':
        key({-1, 0, 0});
        break;
      case 'r':
        key({0, 0, 1});
        break;
      case 'f':
        key({0, 0, -1});
        break;
      case ' ':
        stop = true;
        break;
      case 't':
        take = true;
        break;
      case 'h':
        hand = true;
        break;
      case 'q':
        quit = true;
        break;
      default:
        break;
    }
  }
  if (stop) {
    got = MasterSample{};  // an explicit "no motion"
    held_.reset();
  }
  if (got && !stop) held_ = got, held_at_ = now;
  if (!got && held_ && std::chrono::duration<double, std::milli>(now - held_at_).count() <= hold_ms_) got = held_;
  if (!got && held_) held_.reset();
  if (take || hand || quit) {
    if (!got) got = MasterSample{};
    got->take_over = take;
    got->hand_back = hand;
    got->quit = quit;
  }
  return got;
}

}  // namespace multiscope::nodes
