#pragma once
// The operator's master device, in place of the paper's haptic Phantom:
// stylus pose and velocity and buttons in, force out. Two devices: a scripted
// one (simulated; a script of segments, for tests and demonstrations) and
// the terminal keyboard.
#include <chrono>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace multiscope::nodes {

// What the operator's motion drives.
enum class MasterTarget { stage, arm };

struct MasterSample {
  cv::Point3d pose_mm;        // stylus position
  cv::Point3d velocity_mm_s;  // stylus velocity (a gamepad: its deflection, in [-1, 1])
  MasterTarget target = MasterTarget::stage;
  double scale_um_per_mm = 0;  // > 0: this sample's own scaling (a gamepad: um/s at full deflection); 0: the node's
  bool dead_man = false;       // the enabling button is held: without it, no motion
  bool take_over = false;      // pressed since the last sample
  bool hand_back = false;      // pressed since the last sample
  bool resume = true;          // with hand_back: the interrupted automatic task starts again
  bool quit = false;
};

class MasterDevice {
 public:
  virtual ~MasterDevice() = default;
  // The device's input since the last call, or nothing when it said nothing
  // (then the operator's dead-man rule counts the silence).
  virtual std::optional<MasterSample> poll() = 0;
  // The force the stylus should render, in newtons.
  virtual void apply_force(const cv::Point3d& force_n) = 0;
  virtual std::string describe() const = 0;
  // A script that has run out (the device says nothing from then on).
  virtual bool finished() const { return false; }
};

// One stretch of a script: for duration_s the stylus moves at velocity_mm_s
// with the dead-man button as given; `press` ("take_over", "hand_back") is
// pressed at the segment's start; a silent segment reports nothing at all
// (a device that stopped talking).
struct ScriptSegment {
  double duration_s = 0;
  cv::Point3d velocity_mm_s;
  bool dead_man = false;
  std::string press;
  bool resume = true;  // hand_back: resume the interrupted task
  bool silent = false;
};

// Parses a script: a JSON array of segments, e.g.
//   [{"press": "take_over"},
//    {"duration_s": 1, "velocity_mm_s": [2, 0, 0], "dead_man": true},
//    {"duration_s": 1, "velocity_mm_s": [2, 0, 0], "dead_man": false},
//    {"duration_s": 1, "silent": true},
//    {"press": "hand_back", "resume": true}]
// InputError naming the segment and the key for anything else.
std::vector<ScriptSegment> parse_master_script(const std::string& json_text, const std::string& what);

class ScriptedMaster : public MasterDevice {
 public:
  // The script's clock starts at the first poll.
  explicit ScriptedMaster(std::vector<ScriptSegment> script, std::string name = "script");
  std::optional<MasterSample> poll() override;
  void apply_force(const cv::Point3d& force_n) override { last_force_n_ = force_n; }
  std::string describe() const override { return "scripted master (" + name_ + ")"; }
  bool finished() const override { return finished_; }
  cv::Point3d last_force_n() const { return last_force_n_; }

 private:
  using Clock = std::chrono::steady_clock;
  std::vector<ScriptSegment> script_;
  std::string name_;
  std::optional<Clock::time_point> start_;
  size_t pressed_upto_ = 0;  // segments whose press was reported
  double pose_t_s_ = 0;
  MasterSample state_;
  bool finished_ = false;
  cv::Point3d last_force_n_;
};

// The terminal as a master: arrows or w/a/s/d move x/y, r/f move z (each key
// is 1 mm/s of the stylus while it is held: key repeat keeps the input
// alive, and a key counts as held for hold_ms after it came, which covers
// the repeat delay); space stops at once; t takes over, h hands back, q quits.
// The terminal is put in raw mode while the device exists.
class KeyboardMaster : public MasterDevice {
 public:
  explicit KeyboardMaster(int fd = 0, double hold_ms = 550);
  ~KeyboardMaster() override;
  KeyboardMaster(const KeyboardMaster&) = delete;
  KeyboardMaster& operator=(const KeyboardMaster&) = delete;
  std::optional<MasterSample> poll() override;
  void apply_force(const cv::Point3d& force_n) override { last_force_n_ = force_n; }
  std::string describe() const override { return "keyboard master"; }

 private:
  using Clock = std::chrono::steady_clock;
  int fd_;
  double hold_ms_;
  bool restored_ = true;
  struct Saved;
  std::unique_ptr<Saved> saved_;
  std::string pending_;
  std::optional<MasterSample> held_;
  Clock::time_point held_at_{};
  cv::Point3d last_force_n_;
};

}  // namespace multiscope::nodes
