#include "multiscope/nodes/assemble_task.h"

#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/net/telemetry.h"
#include "multiscope/nodes/remote_manipulator.h"
#include "multiscope/nodes/remote_stage.h"
#include "multiscope/track/gripper_path.h"

namespace multiscope::nodes {

namespace pb = net::pb;
using namespace std::chrono_literals;

namespace {
// Thrown inside the task's capture and wait when the task is to stop.
struct TaskCancelled {};
constexpr size_t kMaxPathPoints = 300;  // of the executed path in a status
}  // namespace

AssembleTask::AssembleTask(AssembleTaskSpec spec, std::unique_ptr<track::MultiViewTracker> tracker,
                           FrameHandoff& frames)
    : ThreadedTask(frames), spec_(std::move(spec)), tracker_(std::move(tracker)) {
  if (spec_.setup.jaw_models.empty()) throw InputError("assemble: no jaw models");
  start();
}

AssembleTask::~AssembleTask() { stop("vision node shut down"); }

void AssembleTask::fill(pb::TaskStatus& s) const {
  s.set_task_id(spec_.id);
  s.set_kind(kind_name());
  s.set_part(spec_.part);
  s.set_target_id(spec_.target_id);
  s.set_goal_x_um(spec_.goal.center_um.x);
  s.set_goal_y_um(spec_.goal.center_um.y);
  s.set_goal_angle_deg(spec_.goal.angle_deg);
  s.set_frames(frame_count_);
  s.set_time_s(elapsed_s());
}

void AssembleTask::add_progress(pb::TaskStatus& s) const {
  const auto add = [](google::protobuf::RepeatedPtrField<pb::PathPoint>* to, const cv::Point3d& p) {
    pb::PathPoint* q = to->Add();
    q->set_x_um(p.x), q->set_y_um(p.y), q->set_z_um(p.z);
  };
  std::lock_guard<std::mutex> lock(progress_mu_);
  for (const cv::Point3d& p : planned_) add(s.mutable_planned_path(), p);
  // At most kMaxPathPoints of the executed path, evenly spread, the newest always among them.
  const size_t n = executed_.size(), step = std::max<size_t>(1, (n + kMaxPathPoints - 1) / kMaxPathPoints);
  for (size_t i = (n - 1) % step; i < n; i += step) add(s.mutable_executed_path(), executed_[i]);
  s.set_leg(leg_);
  for (const control::AssemblyLegReport& l : legs_) {
    pb::AssemblyLeg* m = s.add_legs();
    m->set_name(l.name), m->set_time_s(l.time_s), m->set_ok(l.ok), m->set_why(l.why);
  }
}

pb::TaskStatus AssembleTask::running_status() const {
  pb::TaskStatus s;
  fill(s);
  s.set_state(pb::TASK_RUNNING);
  add_progress(s);
  return s;
}

void AssembleTask::check_running() const {
  if (frames_.cancelled()) throw TaskCancelled{};
  if (elapsed_s() > spec_.timeout_s)
    throw RuntimeFailure("assemble: timed out after " + std::to_string(spec_.timeout_s) + " s");
}

std::vector<cv::Mat> AssembleTask::capture() {
  check_running();
  // The set the loop publishes next may have been taken before this call; the one after was not. Frames
  // rendered from the stage node's word (the simulator's) must also be from a word sent after this call: a
  // move that just ended may not have reached them yet. A few frames at most (clocks apart across hosts).
  const std::int64_t called_ns = net::unix_time_ns();
  std::optional<FrameHandoff::Frames> f = frames_.wait_newer(frames_.latest_frame() + 1, 10s);
  for (int k = 0; k < 5 && f && f->state_unix_ns != 0 && f->state_unix_ns < called_ns; ++k)
    f = frames_.wait_newer(f->frame, 10s);
  if (!f) throw TaskCancelled{};
  ++frame_count_;
  frame_stage_ = f->stage;
  return *f->views;
}

pb::TaskStatus AssembleTask::assemble(stage::Stage& st, stage::Manipulator& arm) {
  control::AssemblyTargets tg;
  tg.part = 0;
  tg.others = spec_.others;
  const std::vector<control::JawModelsAtHeight>& jaws = spec_.setup.jaw_models;
  int jaw_ids[2] = {0, 0};
  // Where the jaws are: the arm's xy through the mount, at the wrist's reading (its offset is measured later);
  // their tips' inner corners one half opening either side of the midpoint.
  const stage::StagePosition at = arm.position();
  const cv::Point2d tip = cv::Point2d(at.x_um, at.y_um) + spec_.setup.mount_origin_um;
  const double angle = arm.wrist_angle_deg(), opening = arm.jaw_width_um();
  for (int k = 0; k < 2; ++k) {
    const cv::Point2d corner = tip + track::jaw_normal(angle) * ((k == 0 ? 1.0 : -1.0) * opening / 2);
    jaw_ids[k] = tracker_->add_target(k == 0 ? jaws.back().plus : jaws.back().minus, corner, angle);
  }
  tg.plus_jaw = jaw_ids[0], tg.minus_jaw = jaw_ids[1];
  tg.shape = spec_.shape;
  tg.part_model = spec_.part_model;
  tg.jaw_models = jaws;

  control::AssemblyIO io;
  io.capture = [this] { return capture(); };
  io.wait = [this](double) { check_running(); };  // the next capture waits for the cameras' next frames
  io.stage = &st;
  io.manipulator = &arm;
  io.frame_stage = [this]() -> std::optional<stage::StagePosition> { return frame_stage_; };
  io.mount_z_origin_um = spec_.setup.mount_z_origin_um;
  io.leg_started = [this](const std::string& leg) {
    std::lock_guard<std::mutex> lock(progress_mu_);
    leg_ = leg;
  };
  io.leg_ended = [this](const control::AssemblyLegReport& l) {
    std::lock_guard<std::mutex> lock(progress_mu_);
    legs_.push_back(l);
  };
  io.planned = [this](const std::vector<cv::Point3d>& path) {
    std::lock_guard<std::mutex> lock(progress_mu_);
    planned_ = path;
  };
  io.tip_seen = [this](const cv::Point3d& seen) {
    std::lock_guard<std::mutex> lock(progress_mu_);
    executed_.push_back(seen);
  };
  if (spec_.setup.focus) {
    io.focus = [this, &st](const track::TargetState& part, std::string& why, double& time_s) {
      focus::FocusIO fio;
      fio.names = spec_.names;
      fio.stage = &st;
      fio.capture = [this, &st] {
        const double z = st.position().z_um;  // a set taken at the stage's z now
        check_running();
        std::optional<FrameHandoff::Frames> f = frames_.wait_newer(frames_.latest_frame(), 10s);
        for (int k = 0; k < 15 && f && std::abs(f->stage.z_um - z) > 0.5; ++k) f = frames_.wait_newer(f->frame, 10s);
        if (!f) throw TaskCancelled{};
        ++frame_count_;
        return to_capture(*f);
      };
      fio.wait = [this](double dt_s) {
        check_running();
        std::this_thread::sleep_for(std::chrono::duration<double>(dt_s));
      };
      const focus::AutofocusResult a = focus::autofocus(
          fio, focus::target_regions(spec_.views, part.um, part.angle_deg, part.size_um), spec_.autofocus);
      time_s = a.time_s;
      return a.succeeded || (why = a.reason, false);
    };
  }
  const control::AssemblyResult r =
      control::assemble(*tracker_, tg, spec_.goal, spec_.high_view, io, spec_.setup.options);
  pb::TaskStatus s;
  s.set_state(r.succeeded ? pb::TASK_SUCCEEDED : pb::TASK_FAILED);
  s.set_reason(r.reason);
  s.set_placement_error_um(std::isfinite(r.placement_error_um) ? r.placement_error_um : -1);
  s.set_angle_error_deg(std::isfinite(r.angle_error_deg) ? r.angle_error_deg : -1);
  s.set_replacements(r.replacements);
  return s;
}

void AssembleTask::stop_devices(pb::TaskStatus& s, stage::Stage* st, stage::Manipulator* arm, const std::string& why) {
  for (stage::Stage* d : {static_cast<stage::Stage*>(arm), st}) {
    if (!d) continue;
    try {
      d->stop(why);
    } catch (const std::exception& e) {
      s.set_reason(s.reason() + " (stopping the " + (d == st ? "stage" : "manipulator") + ": " + e.what() + ")");
    }
  }
}

pb::TaskStatus AssembleTask::body() {
  pb::TaskStatus s;
  std::unique_ptr<RemoteStage> st;
  std::unique_ptr<RemoteManipulator> arm;
  try {
    st = std::make_unique<RemoteStage>(spec_.stage, spec_.travel);
    arm = std::make_unique<RemoteManipulator>(spec_.stage, spec_.arm_travel);
    s = assemble(*st, *arm);
  } catch (const TaskCancelled&) {
    s.set_state(pb::TASK_CANCELLED);
    s.set_reason(cancel_reason());
    stop_devices(s, st.get(), arm.get(), s.reason());
  } catch (const std::exception& e) {
    s.set_state(pb::TASK_FAILED);
    s.set_reason(e.what());
    stop_devices(s, st.get(), arm.get(), std::string("vision task failed: ") + e.what());
  }
  fill(s);
  add_progress(s);
  return s;
}

}  // namespace multiscope::nodes
