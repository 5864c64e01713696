#pragma once
// The vision node's assembly (control/assembly_task.h) on a thread of its
// own: the part picked with the stage node's manipulator and placed at a goal
// on the plate, the stage and the arm driven through a RemoteStage and a
// RemoteManipulator (their move polls keep the stage node's watchdog quiet),
// each frame set taken from the node's loop through a FrameHandoff. The task
// has its own tracker: the part, both jaws (acquired where the manipulator's
// reading puts them, through the mount) and the other parts it must keep
// clear of. Cancelling
// stops the stage and the manipulator before the thread ends.
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "multiscope/control/assembly_task.h"
#include "multiscope/focus/autofocus.h"
#include "multiscope/net/request_client.h"
#include "multiscope/nodes/frame_handoff.h"
#include "multiscope/nodes/node_task.h"

namespace multiscope::nodes {

// What the vision node needs to assemble, beyond the parts database: the
// jaws' models, the mount's height and how to run the task.
struct AssemblySetup {
  // The jaws taught at several heights (their blur depends on it); not empty.
  std::vector<control::JawModelsAtHeight> jaw_models;
  // The jaws' world z at the arm's z 0, and their tips' world xy at the arm's (0, 0) (rig::RigConfig's mount).
  double mount_z_origin_um = -1000;
  cv::Point2d mount_origin_um{0, 0};
  bool focus = false;  // focus the centred part before planning (optics with a depth of field)
  control::AssemblyOptions options;
};

struct AssembleTaskSpec {
  std::string id;  // the command id that started it
  std::string part;
  int target_id = 0;
  std::vector<int> others;  // the tracker's targets of the other parts, to keep clear of
  int high_view = 0;
  control::AssemblyGoal goal;  // plate coordinates
  double timeout_s = 300;
  control::PartFootprint shape;  // the part's sizes and heights
  track::TargetModel part_model;
  AssemblySetup setup;
  // Focus: the search, the views' geometry and names (setup.focus).
  focus::AutofocusOptions autofocus;
  std::vector<geometry::ViewGeometry> views;
  std::vector<std::string> names;
  net::RequestClientOptions stage;  // the stage node: its stage and its manipulator
  stage::StageTravel travel, arm_travel;
};

class AssembleTask : public ThreadedTask {
 public:
  // Starts the thread. `tracker` holds the part (seeded by the node) as target 0 and spec.others.
  AssembleTask(AssembleTaskSpec spec, std::unique_ptr<track::MultiViewTracker> tracker, FrameHandoff& frames);
  ~AssembleTask() override;  // cancels (if still running) and joins

  const AssembleTaskSpec& spec() const { return spec_; }
  const std::string& id() const override { return spec_.id; }
  std::string kind_name() const override { return "assemble"; }
  const std::string& part() const override { return spec_.part; }
  int target_id() const override { return spec_.target_id; }
  // With the leg running and the legs done.
  net::pb::TaskStatus running_status() const override;

 private:
  net::pb::TaskStatus body() override;
  net::pb::TaskStatus assemble(stage::Stage& st, stage::Manipulator& arm);
  // The first frame set the cameras began after this call: the arm and the
  // stage where they are now (the loop may be rendering one from before).
  std::vector<cv::Mat> capture();
  void check_running() const;  // TaskCancelled, or RuntimeFailure past the timeout
  void stop_devices(net::pb::TaskStatus& s, stage::Stage* st, stage::Manipulator* arm, const std::string& why);
  void fill(net::pb::TaskStatus& s) const;          // id, kind, part, goal, frames, time
  void add_progress(net::pb::TaskStatus& s) const;  // the leg, the legs done, the paths

  AssembleTaskSpec spec_;
  std::unique_ptr<track::MultiViewTracker> tracker_;
  std::optional<stage::StagePosition> frame_stage_;  // of the last set captured (the task's thread only)
  mutable std::mutex progress_mu_;                   // leg_, legs_ and the paths
  std::string leg_;
  std::vector<control::AssemblyLegReport> legs_;
  std::vector<cv::Point3d> planned_, executed_;
};

}  // namespace multiscope::nodes
