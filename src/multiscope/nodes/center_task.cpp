#include "multiscope/nodes/center_task.h"

#include "multiscope/common/error.h"
#include "multiscope/nodes/remote_stage.h"

namespace multiscope::nodes {

namespace pb = net::pb;
using namespace std::chrono_literals;

namespace {
// Thrown inside the task's capture and wait when the task is to stop.
struct TaskCancelled {};
}  // namespace

CenterTask::CenterTask(CenterTaskSpec spec, std::unique_ptr<track::MultiViewTracker> tracker, FrameHandoff& frames)
    : spec_(std::move(spec)), tracker_(std::move(tracker)), frames_(frames), started_(Clock::now()) {
  frames_.reset();
  thread_ = std::thread([this] { run(); });
}

CenterTask::~CenterTask() {
  if (thread_.joinable()) cancel("vision node shut down");
}

void CenterTask::cancel(const std::string& why) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (cancel_reason_.empty()) cancel_reason_ = why;
  }
  frames_.cancel();
  if (thread_.joinable()) thread_.join();  // the task has stopped the stage when this returns
}

pb::TaskStatus CenterTask::result() const {
  std::lock_guard<std::mutex> lock(mu_);
  return result_;
}

pb::TaskStatus CenterTask::running_status() const {
  pb::TaskStatus s;
  s.set_task_id(spec_.id);
  s.set_state(pb::TASK_RUNNING);
  s.set_part(spec_.part);
  s.set_target_id(spec_.target_id);
  s.set_frames(frame_count_);
  s.set_time_s(std::chrono::duration<double>(Clock::now() - started_).count());
  return s;
}

pb::TaskStatus CenterTask::servo(control::ServoIO& io) {
  const control::ServoResult r = control::center_target(*tracker_, 0, spec_.high_view, io, spec_.servo);
  pb::TaskStatus s;
  s.set_state(r.succeeded ? pb::TASK_SUCCEEDED : pb::TASK_FAILED);
  s.set_reason(r.reason);
  s.set_residual_px(r.residual_px);
  s.set_residual_um(r.residual_um);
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

void CenterTask::run() {
  pb::TaskStatus s;
  std::unique_ptr<RemoteStage> st;
  try {
    st = std::make_unique<RemoteStage>(spec_.stage, spec_.travel);
    uint64_t seen = 0;
    stage::StagePosition seen_stage;
    control::ServoIO io;
    io.stage = st.get();
    io.capture = [&] {
      const std::optional<FrameHandoff::Frames> f = frames_.wait_newer(seen, 10s);
      if (!f) throw TaskCancelled{};
      seen = f->frame;
      seen_stage = f->stage;
      ++frame_count_;
      return *f->views;
    };
    io.frame_stage = [&]() -> std::optional<stage::StagePosition> { return seen_stage; };
    io.wait = [&](double) {  // the next capture waits for the camera's next frame
      if (frames_.cancelled()) throw TaskCancelled{};
    };
    s = servo(io);
  } catch (const TaskCancelled&) {
    std::string why;
    {
      std::lock_guard<std::mutex> lock(mu_);
      why = cancel_reason_;
    }
    s.set_state(pb::TASK_CANCELLED);
    s.set_reason(why);
    stop_stage(s, st.get(), why);
  } catch (const std::exception& e) {
    s.set_state(pb::TASK_FAILED);
    s.set_reason(e.what());
    stop_stage(s, st.get(), std::string("vision task failed: ") + e.what());
  }
  s.set_task_id(spec_.id);
  s.set_part(spec_.part);
  s.set_target_id(spec_.target_id);
  s.set_frames(frame_count_);
  s.set_time_s(std::chrono::duration<double>(Clock::now() - started_).count());
  st.reset();
  std::lock_guard<std::mutex> lock(mu_);
  result_ = s;
  done_ = true;
}

}  // namespace multiscope::nodes
