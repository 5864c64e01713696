// The vision node's task: the selective field of view on its own thread
// (CenterTask), started, cancelled and reported from the node's loop.
#include <algorithm>

#include "multiscope/common/error.h"
#include "multiscope/nodes/vision_node.h"

namespace multiscope::nodes {

namespace pb = net::pb;

void VisionNode::start_task(const std::string& task_id, const pb::CenterTarget& request, int target_id, TaskKind kind) {
  const auto it = std::find_if(targets_.begin(), targets_.end(), [&](const Target& t) { return t.id == target_id; });
  CenterTaskSpec spec;
  spec.kind = kind;
  spec.id = task_id;
  spec.request = request;
  spec.part = it->model.name;
  spec.target_id = target_id;
  spec.high_view = high_view_;
  spec.servo.tolerance_px = request.tolerance_px() > 0 ? request.tolerance_px() : 0.5;
  spec.servo.timeout_s = request.timeout_s() > 0 ? request.timeout_s() : 60;
  spec.servo.speed_um_s = request.speed_um_s() > 0 ? request.speed_um_s() : options_.rig.stage.max_speed_um_s;
  spec.servo.frame_interval_s = 1.0 / options_.frame_rate_hz;
  spec.autofocus.move.frame_interval_s = spec.servo.frame_interval_s;
  spec.autofocus.move.speed_um_s = options_.rig.stage.max_speed_um_s;
  spec.views = views_;
  for (const auto& c : options_.rig.cameras) spec.names.push_back(c.name);
  spec.focus_truth = options_.focus_truth;
  spec.stage = options_.stage;
  spec.travel = options_.rig.stage;
  // The task's own tracker starts where the loop's sees the part, or acquires it.
  auto tracker = std::make_unique<track::MultiViewTracker>(views_);
  seed(*tracker, *it);
  task_ = std::make_unique<CenterTask>(std::move(spec), std::move(tracker), task_frames_);
}

void VisionNode::cancel_task(const std::string& why) {
  if (!task_) return;
  task_->cancel(why);
  finish_task_if_done();
}

void VisionNode::finish_task_if_done() {
  if (!task_ || !task_->done()) return;
  task_->cancel("finished");  // joins the thread; the reason is not used once done
  last_task_ = task_->result();
  task_.reset();
  if (last_task_->kind() == "assemble") add_assembly_truth(*last_task_);
  const pb::TaskStatus& s = *last_task_;
  const std::string outcome = s.kind() == "focus"      ? "z " + std::to_string(s.z_um()) + " um"
                              : s.kind() == "assemble" ? "placed " + std::to_string(s.placement_error_um()) + " um, " +
                                                             std::to_string(s.angle_error_deg()) + " deg off the goal"
                                                       : "residual " + std::to_string(s.residual_px()) + " px";
  log("task " + s.task_id() + " (" + s.kind() + "): " + pb::TaskState_Name(s.state()) +
      (s.reason().empty() ? "" : ": " + s.reason()) + " after " + std::to_string(s.frames()) + " frames, " + outcome);
  pb::Telemetry t;
  *t.mutable_task_status() = s;
  publisher_->publish("vision.task", std::move(t));
}

void VisionNode::publish_task_progress() {
  pb::Telemetry t;
  pb::TaskStatus* s = t.mutable_task_status();
  *s = task_->running_status();
  if (task_->kind_name() == "focus") s->set_z_um(stage_.z_um());
  // The loop's own view of the part: how far it is from the high zoom's centre.
  const pb::TargetState* st = last_state(task_->target_id());
  if (task_->kind_name() == "center" && st && st->tracked() && high_view_ < st->views_size()) {
    const geometry::ViewGeometry& g = views_[size_t(high_view_)];
    const cv::Point2d centre((g.size_px.width - 1) / 2.0, (g.size_px.height - 1) / 2.0);
    const pb::ViewObservation& o = st->views(high_view_);
    const cv::Point2d at = o.found() ? cv::Point2d(o.x_px(), o.y_px()) : g.to_px(cv::Point2d(st->x_um(), st->y_um()));
    s->set_residual_px(cv::norm(at - centre));
    s->set_residual_um(cv::norm(g.to_um(at) - g.to_um(centre)));
  }
  publisher_->publish("vision.task", std::move(t));
}

}  // namespace multiscope::nodes
