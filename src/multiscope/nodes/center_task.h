#pragma once
// The selective field of view as the vision node runs it: on a thread of its
// own, with its own tracker (seeded by the node) and its own RemoteStage,
// whose move-status polls are the heartbeats that keep the stage node's
// watchdog quiet. Frames come from the node's loop through a FrameHandoff.
// Cancelling stops the stage before the thread ends.
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "multiscope/control/selective_fov.h"
#include "multiscope/net/request_client.h"
#include "multiscope/nodes/frame_handoff.h"
#include "multiscope/net/protocol.h"

namespace multiscope::nodes {

struct CenterTaskSpec {
  std::string id;                 // the command id that started it
  net::pb::CenterTarget request;  // as asked (kept to resume after a take-over)
  std::string part;
  int target_id = 0;
  int high_view = 0;
  control::ServoOptions servo;
  net::RequestClientOptions stage;  // the stage node
  stage::StageTravel travel;
};

class CenterTask {
 public:
  // Starts the thread. `tracker` holds the target (seeded by the node) as its only target.
  CenterTask(CenterTaskSpec spec, std::unique_ptr<track::MultiViewTracker> tracker, FrameHandoff& frames);
  ~CenterTask();  // cancels (if still running) and joins
  CenterTask(const CenterTask&) = delete;
  CenterTask& operator=(const CenterTask&) = delete;

  const CenterTaskSpec& spec() const { return spec_; }
  bool done() const { return done_; }
  // Stops the task with `why` and waits until its thread has stopped the stage.
  void cancel(const std::string& why);
  // RUNNING, with its frames and time so far: what the node reports until it
  // has taken the result (finish_task_if_done).
  net::pb::TaskStatus running_status() const;
  net::pb::TaskStatus result() const;  // once done()

 private:
  void run();
  net::pb::TaskStatus servo(control::ServoIO& io);
  void stop_stage(net::pb::TaskStatus& s, stage::Stage* st, const std::string& why);

  using Clock = std::chrono::steady_clock;
  CenterTaskSpec spec_;
  std::unique_ptr<track::MultiViewTracker> tracker_;
  FrameHandoff& frames_;
  Clock::time_point started_;
  std::atomic<int> frame_count_{0};
  std::atomic<bool> done_{false};
  mutable std::mutex mu_;  // cancel_reason_ and result_
  std::string cancel_reason_;
  net::pb::TaskStatus result_;
  std::thread thread_;
};

}  // namespace multiscope::nodes
