#include "multiscope/nodes/center_task.h"

#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/nodes/remote_stage.h"

namespace multiscope::nodes {

namespace pb = net::pb;
using namespace std::chrono_literals;

namespace {
// Thrown inside the task's capture and wait when the task is to stop.
struct TaskCancelled {};
}  // namespace

CenterTask::CenterTask(CenterTaskSpec spec, std::unique_ptr<track::MultiViewTracker> tracker, FrameHandoff& frames)
    : ThreadedTask(frames), spec_(std::move(spec)), tracker_(std::move(tracker)) {
  start();
}

CenterTask::~CenterTask() { stop("vision node shut down"); }

pb::TaskStatus CenterTask::running_status() const {
  pb::TaskStatus s;
  s.set_task_id(spec_.id);
  s.set_state(pb::TASK_RUNNING);
  s.set_kind(kind_name());
  s.set_part(spec_.part);
  s.set_target_id(spec_.target_id);
  s.set_frames(frame_count_);
  s.set_time_s(elapsed_s());
  return s;
}

FrameHandoff::Frames CenterTask::next_frames() {
  const std::optional<FrameHandoff::Frames> f = frames_.wait_newer(seen_, 10s);
  if (!f) throw TaskCancelled{};
  seen_ = f->frame;
  return *f;
}

pb::TaskStatus CenterTask::servo(stage::Stage& st) {
  stage::StagePosition seen_stage;
  control::ServoIO io;
  io.stage = &st;
  io.capture = [&] {
    const FrameHandoff::Frames f = next_frames();
    seen_stage = f.stage;
    ++frame_count_;
    return *f.views;
  };
  io.frame_stage = [&]() -> std::optional<stage::StagePosition> { return seen_stage; };
  io.wait = [&](double) {  // the next capture waits for the camera's next frame
    if (frames_.cancelled()) throw TaskCancelled{};
  };
  const control::ServoResult r = control::center_target(*tracker_, 0, spec_.high_view, io, spec_.servo);
  pb::TaskStatus s;
  s.set_state(r.succeeded ? pb::TASK_SUCCEEDED : pb::TASK_FAILED);
  s.set_reason(r.reason);
  s.set_residual_px(r.residual_px);
  s.set_residual_um(r.residual_um);
  return s;
}

pb::TaskStatus CenterTask::focus(stage::Stage& st) {
  pb::TaskStatus s;
  // Where the part is: the task's tracker on the next frames.
  std::optional<track::TargetState> pose;
  stage::StagePosition posed_at;
  for (int i = 0; i < 10 && !pose; ++i) {
    const FrameHandoff::Frames f = next_frames();
    ++frame_count_;
    const track::TrackFrame t = tracker_->update(*f.views, elapsed_s());
    if (t.targets.at(0).tracked) pose = t.targets[0], posed_at = f.stage;
  }
  if (!pose) {
    s.set_state(pb::TASK_FAILED);
    s.set_reason("focus: the tracker does not find " + spec_.part + " in " + std::to_string(frame_count_) + " frames");
    return s;
  }
  focus::FocusIO io;
  io.names = spec_.names;
  io.stage = &st;
  io.capture = [&] {
    // A frame set taken after the move has ended: at the stage's z now (the
    // loop's camera may render a frame or two behind the stage's telemetry).
    const double z = st.position().z_um;
    FrameHandoff::Frames f = next_frames();
    for (int k = 0; k < 15 && std::abs(f.stage.z_um - z) > 0.5; ++k) f = next_frames();
    ++frame_count_;
    return to_capture(f);
  };
  io.wait = [&](double dt_s) {
    if (frames_.cancelled()) throw TaskCancelled{};
    if (elapsed_s() > spec_.servo.timeout_s)
      throw RuntimeFailure("focus: timed out after " + std::to_string(spec_.servo.timeout_s) + " s");
    std::this_thread::sleep_for(std::chrono::duration<double>(dt_s));
  };
  const auto regions = focus::target_regions(spec_.views, pose->um, pose->angle_deg, pose->size_um);
  // The fine pass in the highest zoom that sees the part (the high zoom once it is centred).
  focus::AutofocusOptions o = spec_.autofocus;
  for (int v = int(regions.size()) - 1; v > o.coarse_view && o.fine_view < 0; --v)
    if (regions[size_t(v)]) o.fine_view = v;
  const focus::AutofocusResult a = focus::autofocus(io, regions, o);
  s.set_state(a.succeeded ? pb::TASK_SUCCEEDED : pb::TASK_FAILED);
  s.set_reason(a.reason);
  s.set_z_um(a.z_um);
  const std::optional<double> truth = spec_.focus_truth ? spec_.focus_truth(posed_at, pose->um) : std::nullopt;
  s.set_truth_known(truth.has_value());
  if (truth) s.set_error_um(a.z_um - *truth);
  return s;
}

void CenterTask::stop_stage(pb::TaskStatus& s, stage::Stage* st, const std::string& why) {
  if (!st) return;
  try {
    st->stop(why);
  } catch (const std::exception& e) {
    s.set_reason(s.reason() + " (stopping the stage: " + e.what() + ")");
  }
}

pb::TaskStatus CenterTask::body() {
  pb::TaskStatus s;
  std::unique_ptr<RemoteStage> st;
  try {
    st = std::make_unique<RemoteStage>(spec_.stage, spec_.travel);
    s = spec_.kind == TaskKind::focus ? focus(*st) : servo(*st);
  } catch (const TaskCancelled&) {
    s.set_state(pb::TASK_CANCELLED);
    s.set_reason(cancel_reason());
    stop_stage(s, st.get(), s.reason());
  } catch (const std::exception& e) {
    s.set_state(pb::TASK_FAILED);
    s.set_reason(e.what());
    stop_stage(s, st.get(), std::string("vision task failed: ") + e.what());
  }
  s.set_task_id(spec_.id);
  s.set_kind(kind_name());
  s.set_part(spec_.part);
  s.set_target_id(spec_.target_id);
  s.set_frames(frame_count_);
  s.set_time_s(elapsed_s());
  return s;
}

}  // namespace multiscope::nodes
