#pragma once
// Zaber ASCII (X-MCC, X-LSM, ... at 115200 baud 8N1, or over TCP): commands
// `/DEVICE AXIS ID command data`, each answered by one `@` reply with the
// same message id; replies with another id (a late answer to an old command)
// are skipped, as are alerts (`!`, a fault flag in one is kept for the next
// status) and info lines (`#`). Positions are microsteps (times
// `um_per_step`, less `origin_um`); speeds are microsteps/s times 1.6384.
// Commands used: get pos, get limit.min, get limit.max, get maxspeed,
// set maxspeed, get device.id, move abs, home, stop. Done means IDLE on
// every axis, no fault flag, and at the target. An axis with WR or WH (no
// reference position) is not moved: the user is told to run home.
#include <array>
#include <map>
#include <mutex>
#include <string>

#include "multiscope/stage/controller.h"
#include "multiscope/stage/port.h"
#include "multiscope/stage/stage_uri.h"
#include "multiscope/stage/zaber_reply.h"

namespace multiscope::stage {

class ZaberController : public Controller {
 public:
  explicit ZaberController(const StageUri& uri);
  ControllerInfo connect() override;
  std::string move_refusal(const std::array<bool, 3>& axes) override;
  void move(const StagePosition& target, const std::array<bool, 3>& axes, double speed_um_s) override;
  MotionStatus status(const std::array<bool, 3>& axes) override;
  std::string error_after_move() override;
  std::string halt() override;
  void start_home() override;
  std::string home_result() override;
  StagePosition position() override;
  std::string describe_move(const StagePosition& target, const std::array<bool, 3>& axes) const override;

 private:
  // One command to one axis and its reply (OK or RJ).
  ZaberMessage exchange(Port::Session& s, int i, const std::string& command);
  ZaberMessage exchange_to(Port::Session& s, int device, int axis, const std::string& command);
  // As exchange(), but RJ is a ControllerRefusal naming the reason.
  ZaberMessage accepted(Port::Session& s, int i, const std::string& command);
  long long number(Port::Session& s, int i, const std::string& command);
  std::string axis_name(int i) const;
  long long to_steps(int i, double um) const;
  double to_um(int i, long long steps) const { return double(steps) * um_per_step_ - origin_um_[size_t(i)]; }
  bool mapped(int i) const { return axes_[size_t(i)].zaber_device > 0; }

  StageUri uri_;
  double um_per_step_;
  std::array<double, 3> origin_um_;
  Port port_;
  std::array<ControllerAxis, 3> axes_;  // device 0 = not mapped
  int next_id_ = 0;
  mutable std::mutex state_mu_;
  std::array<std::string, 3> flags_;   // the last warning flag of each axis
  std::array<std::string, 3> alerts_;  // a fault flag an alert brought
  std::array<long long, 3> target_steps_{};
  std::array<long long, 3> maxspeed_{};  // the setting last set or read
};

}  // namespace multiscope::stage
