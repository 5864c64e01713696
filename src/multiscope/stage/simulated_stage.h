#pragma once
// A simulated X/Y/Z stage with the paper's piezo Nanomotor figures: 5 mm of
// travel, at most 1 mm/s. Two regimes, as the motors have: coarse stepping at
// the commanded speed with limited acceleration, then fine (piezo)
// positioning that settles exponentially onto the target and quantises to the
// fine resolution. It runs on its own clock, advanced by advance(dt): a
// simulation is deterministic and faster than real time; a stage node
// advances it from a real-time loop.
#include <mutex>
#include <optional>

#include "multiscope/stage/stage.h"

namespace multiscope::stage {

struct StageDynamics {
  double accel_um_s2 = 5000;          // coarse stepping acceleration
  double coarse_resolution_um = 0.5;  // coarse step size
  double fine_range_um = 5;           // the piezo takes over within this distance
  double fine_resolution_um = 0.01;   // 10 nm
  double fine_time_constant_s = 0.01;
  double settle_time_s = 0.02;  // within fine resolution for this long = settled
};

class SimulatedStage : public Stage {
 public:
  explicit SimulatedStage(StageTravel limits = {}, StageDynamics dynamics = {}, StagePosition start = {});

  std::future<MoveResult> move_to(const MoveRequest& request) override;
  void stop(const std::string& why) override;
  std::future<MoveResult> home() override;
  void set_velocity(double um_s) override;
  double velocity() const override;
  StagePosition position() const override;
  bool moving() const override;
  const StageTravel& limits() const override { return limits_; }

  // Advances the stage clock by dt_s (in steps of at most 1 ms).
  void advance(double dt_s);
  double clock_s() const;

 private:
  struct Move {
    MoveRequest request;
    std::promise<MoveResult> done;
    double started_s = 0;
    double settled_for_s = 0;
  };
  void step(double dt);
  void finish(MoveStatus s, const std::string& why);

  StageTravel limits_;
  StageDynamics dyn_;
  mutable std::mutex mu_;
  StagePosition pos_;
  double vx_ = 0, vy_ = 0, vz_ = 0;  // um/s
  double velocity_um_s_;
  double clock_s_ = 0;
  std::optional<Move> move_;
};

}  // namespace multiscope::stage
