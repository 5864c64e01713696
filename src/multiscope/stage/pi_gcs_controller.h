#pragma once
// PI GCS 2.0 (C-884, C-867, E-873 ...): plain-text commands ending in LF.
// Commands are silent; errors are read with ERR? after each one (an error
// stays until ERR? reads it). On connect: *IDN?, SAI?, SVO?, FRF?, TMN?,
// TMX?, VEL?, POS? and ERR? (to clear a stale error). Moves are MOV (with
// VEL first when the speed changes); the motion status is #5 (the mask of
// moving axes) and then ONT? (on target: settled in the servo's window);
// after the move, ERR?. Home is SVO on and FRF. Stop is #24, which sets
// error 10; ERR? clears it. Units: controller units (mm by default) times
// `um_per_unit`, less `origin_um`.
#include <array>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "multiscope/stage/controller.h"
#include "multiscope/stage/port.h"
#include "multiscope/stage/stage_uri.h"

namespace multiscope::stage {

class PiGcsController : public Controller {
 public:
  explicit PiGcsController(const StageUri& uri);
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
  std::vector<std::string> query(Port::Session& s, const std::string& command);
  void command(Port::Session& s, const std::string& command);
  int read_error(Port::Session& s);
  // Sends `command`, then ERR?: ControllerRefusal with the code and meaning.
  void checked(Port::Session& s, const std::string& command);
  template <class F>
  auto parsed(Port::Session& s, const std::string& command, F parse);
  StagePosition read_position(Port::Session& s);
  std::vector<std::string> mapped() const;  // the mapped axis ids, x y z order
  std::string mapped_list() const;          // "1 2 3"
  double to_um(int i, double units) const { return units * um_per_unit_ - origin_um_[size_t(i)]; }
  double to_units(int i, double um) const { return (um + origin_um_[size_t(i)]) / um_per_unit_; }

  StageUri uri_;
  double um_per_unit_;
  std::array<double, 3> origin_um_;
  Port port_;
  std::array<std::string, 3> axes_;  // "" = not mapped
  std::vector<std::string> controller_axes_;
  mutable std::mutex state_mu_;  // what the controller last told about its axes
  std::array<bool, 3> referenced_{}, servo_{};
  double velocity_units_ = 0;  // the VEL last set or read (same on every mapped axis once set)
};

}  // namespace multiscope::stage
