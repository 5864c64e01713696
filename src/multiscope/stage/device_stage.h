#pragma once
// The Stage interface on a real controller (controller.h): the travel is the
// controller's intersected with the rig's, and nothing outside it is ever
// sent; a move is refused at once when it would leave it. A background
// thread polls the controller while a move runs (every 10 ms) and reports
// the move done only when the controller says every axis has settled on its
// target and has no error; between moves it refreshes the position (every
// 250 ms), so position() never waits on the wire.
//
// A new move supersedes the running one (its future says so) and goes out at
// once, without a stop in between; stop() always sends the stop, also while
// a move is being sent. A move's timeout is its own (distance / speed x 1.5
// plus a margin, 2 s by default), or the request's when that is shorter;
// when it passes the stage is stopped and the future says which command did
// not settle. Communication failures during a move (a missing or garbled
// reply, a lost connection) are retried, with the port reconnecting, until
// the move's timeout; their last one is named when it expires.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "multiscope/stage/controller.h"
#include "multiscope/stage/stage.h"

namespace multiscope::stage {

struct DeviceStageOptions {
  double move_margin_s = 2;
  double poll_interval_s = 0.01;
  double idle_poll_interval_s = 0.25;
};

// The rig's travel within the controller's; an unmapped axis is pinned at 0.
// InputError when an axis's ranges do not overlap.
StageTravel intersect_travel(const StageTravel& rig, const ControllerInfo& controller);

class DeviceStage : public Stage {
 public:
  // Connects (the controller's on-connect queries): RuntimeFailure when the
  // controller does not answer, InputError when its travel and the rig's
  // do not overlap.
  DeviceStage(std::unique_ptr<Controller> controller, const StageTravel& rig_travel, DeviceStageOptions options = {});
  ~DeviceStage() override;

  std::future<MoveResult> move_to(const MoveRequest& request) override;
  void stop(const std::string& why) override;
  std::future<MoveResult> home() override;
  void set_velocity(double um_s) override;
  double velocity() const override;
  StagePosition position() const override;
  bool moving() const override;
  const StageTravel& limits() const override { return limits_; }

  const ControllerInfo& info() const { return info_; }
  // stop() that throws RuntimeFailure when the controller could not be told.
  void halt(const std::string& why);
  // The position as the controller says it now (RuntimeFailure if it cannot).
  StagePosition read_position();
  // A move's own timeout: distance / speed x 1.5 plus the margin.
  double move_timeout_s(double distance_um, double speed_um_s) const;

 private:
  using Clock = std::chrono::steady_clock;
  struct Move {
    std::uint64_t id = 0;
    std::promise<MoveResult> done;
    std::array<bool, 3> axes{};
    std::string command;  // what was sent, for messages
    bool homing = false;
    bool sent = false;  // the command is out: the controller's status is about this move
    Clock::time_point started, deadline;
    double timeout_s = 0;
    std::string comm_error;  // the last failure to ask about it
  };
  std::future<MoveResult> start(Move m, const std::function<void()>& send);
  void poll_loop();
  bool poll_move(std::unique_lock<std::mutex>& lk);
  void idle_poll();
  void finish(MoveStatus s, const std::string& why);  // mu_ held
  // Stops the move `id` (if it still runs) after its timeout or a fault.
  void end_with_halt(std::uint64_t id, MoveStatus s, const std::string& why);
  std::array<bool, 3> mapped_axes() const;

  std::unique_ptr<Controller> controller_;
  ControllerInfo info_;
  StageTravel limits_;
  DeviceStageOptions options_;
  std::mutex command_mu_;  // moves, homes and stops go out in the order they were made
  mutable std::mutex mu_;  // everything below
  std::condition_variable wake_;
  std::optional<Move> move_;
  std::uint64_t next_id_ = 0;
  StagePosition position_;
  bool device_moving_ = false;
  double velocity_um_s_ = 0;
  bool quit_ = false;
  std::thread poller_;
};

}  // namespace multiscope::stage
