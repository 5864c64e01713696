#pragma once
// The vision node's task on the stage: the selective field of view, or
// autofocus on the stage's z (kind focus: the part's top brought into the
// high zoom's focal plane, measured over the region the task's tracker gives
// it in each view). It runs on a thread of its own, with its own tracker
// (seeded by the node) and its own RemoteStage, whose move-status polls are
// the heartbeats that keep the stage node's watchdog quiet. Frames come from
// the node's loop through a FrameHandoff. Cancelling stops the stage before
// the thread ends.
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "multiscope/control/selective_fov.h"
#include "multiscope/focus/autofocus.h"
#include "multiscope/net/protocol.h"
#include "multiscope/net/request_client.h"
#include "multiscope/nodes/frame_handoff.h"
#include "multiscope/nodes/node_task.h"

namespace multiscope::nodes {

enum class TaskKind { center, focus };

// Where the stage's z brings the top of the part seen at world (x, y) um,
// with the stage at `stage`, into the high zoom's focal plane, when the
// cameras know (the simulator's truth).
using FocusTruthFn = std::function<std::optional<double>(stage::StagePosition stage, cv::Point2d part_um)>;

struct CenterTaskSpec {
  TaskKind kind = TaskKind::center;
  std::string id;                 // the command id that started it
  net::pb::CenterTarget request;  // as asked (kept to resume a centring after a take-over)
  std::string part;
  int target_id = 0;
  int high_view = 0;
  control::ServoOptions servo;  // its timeout_s is a focus task's too
  // Focus: the search, the views' geometry and names, the truth (may be empty).
  focus::AutofocusOptions autofocus;
  std::vector<geometry::ViewGeometry> views;
  std::vector<std::string> names;
  FocusTruthFn focus_truth;
  net::RequestClientOptions stage;  // the stage node
  stage::StageTravel travel;
};

class CenterTask : public ThreadedTask {
 public:
  // Starts the thread. `tracker` holds the target (seeded by the node) as its only target.
  CenterTask(CenterTaskSpec spec, std::unique_ptr<track::MultiViewTracker> tracker, FrameHandoff& frames);
  ~CenterTask() override;  // cancels (if still running) and joins

  const CenterTaskSpec& spec() const { return spec_; }
  const std::string& id() const override { return spec_.id; }
  std::string kind_name() const override { return spec_.kind == TaskKind::focus ? "focus" : "center"; }
  const std::string& part() const override { return spec_.part; }
  int target_id() const override { return spec_.target_id; }
  // With its frames and time so far.
  net::pb::TaskStatus running_status() const override;

 private:
  net::pb::TaskStatus body() override;
  net::pb::TaskStatus servo(stage::Stage& st);
  net::pb::TaskStatus focus(stage::Stage& st);
  // The next frame set from the loop (newer than the last one taken).
  FrameHandoff::Frames next_frames();
  void stop_stage(net::pb::TaskStatus& s, stage::Stage* st, const std::string& why);

  CenterTaskSpec spec_;
  std::unique_ptr<track::MultiViewTracker> tracker_;
  uint64_t seen_ = 0;  // the last frame set taken (the task's thread only)
};

}  // namespace multiscope::nodes
