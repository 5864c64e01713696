#pragma once
// A simulated gripper manipulator: the arm is a simulated XYZ stage (its own
// travel, speed and settling), the wrist turns and the jaws move at their
// speeds to the commanded angle and width. What lies between the jaws is the world's to say (a contact
// function: the width of the part between them at the arm's position, 0 for
// nothing): closing stops there and reports `blocked`. Runs on its own clock,
// advanced by advance(dt), like the simulated stage.
#include <functional>
#include <mutex>
#include <optional>

#include "multiscope/stage/manipulator.h"
#include "multiscope/stage/simulated_stage.h"

namespace multiscope::stage {

// The width of what is between the jaws with the arm at `p` (0: nothing).
// Called with the manipulator's lock held: it must not call back into it.
using JawContactFn = std::function<double(const StagePosition& p)>;

class SimulatedManipulator : public Manipulator {
 public:
  explicit SimulatedManipulator(StageTravel travel = default_travel(), JawLimits jaws = {}, StageDynamics dynamics = {},
                                StagePosition start = {}, double start_width_um = 600, WristLimits wrist = {});

  std::future<MoveResult> move_to(const MoveRequest& request) override { return arm_.move_to(request); }
  void stop(const std::string& why) override;
  std::future<MoveResult> home() override { return arm_.home(); }
  void set_velocity(double um_s) override { arm_.set_velocity(um_s); }
  double velocity() const override { return arm_.velocity(); }
  StagePosition position() const override { return arm_.position(); }
  bool moving() const override { return arm_.moving(); }
  const StageTravel& limits() const override { return arm_.limits(); }

  std::future<JawResult> set_jaws(const JawRequest& request) override;
  double jaw_width_um() const override;
  bool jaws_moving() const override;
  const JawLimits& jaw_limits() const override { return jaw_limits_; }

  std::future<WristResult> turn_wrist(const WristRequest& request) override;
  double wrist_angle_deg() const override;
  bool wrist_moving() const override;
  const WristLimits& wrist_limits() const override { return wrist_limits_; }

  void set_contact(JawContactFn contact);
  void advance(double dt_s);
  double clock_s() const { return arm_.clock_s(); }

  // A micromanipulator's usual reach: 2 mm each way in x and y, 3 mm in z, 1 mm/s.
  static StageTravel default_travel();

 private:
  struct JawMove {
    JawRequest request;
    std::promise<JawResult> done;
    double started_s = 0;
  };
  struct WristMove {
    WristRequest request;
    std::promise<WristResult> done;
    double started_s = 0;
  };
  void step_jaws(double dt, double clock_s);
  void finish_jaws(MoveStatus s, const std::string& why, bool blocked, double clock_s);
  void step_wrist(double dt, double clock_s);
  void finish_wrist(MoveStatus s, const std::string& why, double clock_s);

  SimulatedStage arm_;
  JawLimits jaw_limits_;
  WristLimits wrist_limits_;
  mutable std::mutex mu_;
  double width_um_;
  double angle_deg_ = 0;
  JawContactFn contact_;
  std::optional<JawMove> jaw_move_;
  std::optional<WristMove> wrist_move_;
};

}  // namespace multiscope::stage
