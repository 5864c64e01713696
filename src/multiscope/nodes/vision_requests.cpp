// The vision node's requests, one handler each.
#include <algorithm>

#include "multiscope/common/error.h"
#include "multiscope/nodes/vision_node.h"

namespace multiscope::nodes {

namespace pb = net::pb;

namespace {
// A stream's limits: a frame at least every 100 s, at most the camera loop's
// rate, and a lease the client renews at least every hour.
constexpr double kMinStreamFps = 0.01, kMaxStreamFps = 1000, kMaxStreamLease_s = 3600;
pb::Reply reply_with_task(const std::string& id, const pb::TaskStatus& t) {
  pb::Reply r = net::ok_reply(id);
  *r.mutable_task() = t;
  return r;
}
}  // namespace

pb::Reply VisionNode::handle(const pb::Envelope& e) {
  switch (e.payload_case()) {
    case pb::Envelope::kListTargets:
      return list_targets(e);
    case pb::Envelope::kAddTarget:
      return add_target(e);
    case pb::Envelope::kRemoveTarget:
      return remove_target(e);
    case pb::Envelope::kGetFrames:
      return get_frames(e);
    case pb::Envelope::kStreamFrames:
      return stream_frames(e);
    case pb::Envelope::kSetPipeline:
      return set_pipeline(e);
    case pb::Envelope::kCenterTarget:
      return center_target(e);
    case pb::Envelope::kFocusTarget:
      return focus_target(e);
    case pb::Envelope::kAssembleTarget:
      return assemble_target(e);
    case pb::Envelope::kGetTaskStatus:
      return task_status(e);
    case pb::Envelope::kCancelTask:
      return cancel_task_request(e);
    case pb::Envelope::kTakeOver:
      return take_over(e);
    case pb::Envelope::kHandBack:
      return hand_back(e);
    case pb::Envelope::kHeartbeat:
      return net::ok_reply(e.command_id());
    default:
      break;
  }
  return net::error_reply(e.command_id(), pb::UNKNOWN_PAYLOAD,
                          "the vision node does not serve " + net::payload_name(e));
}

pb::Reply VisionNode::list_targets(const pb::Envelope& e) {
  pb::Reply r = net::ok_reply(e.command_id());
  *r.mutable_targets() = target_list();
  return r;
}

pb::Reply VisionNode::add_target(const pb::Envelope& e) {
  const pb::AddTarget& a = e.add_target();
  if (a.part().empty()) return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "add_target.part: empty");
  if (a.near() && !(a.radius_um() > 0))
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "add_target.radius_um: must be positive with near");
  track::TargetModel model;
  try {
    model = model_of_part(a.part());
  } catch (const InputError& err) {
    return net::error_reply(e.command_id(), pb::UNKNOWN_PART, err.what());
  }
  const int id = add_tracked(
      std::move(model), a.near() ? std::optional<cv::Point2d>(cv::Point2d(a.near_x_um(), a.near_y_um())) : std::nullopt,
      a.radius_um());
  log("target " + std::to_string(id) + ": part " + a.part() + " (from client '" + e.client() + "')");
  pb::Reply r = net::ok_reply(e.command_id());
  *r.mutable_targets() = target_list();
  r.mutable_targets()->set_added_id(id);
  return r;
}

pb::Reply VisionNode::remove_target(const pb::Envelope& e) {
  const int id = e.remove_target().target_id();
  const auto it = std::find_if(targets_.begin(), targets_.end(), [&](const Target& t) { return t.id == id; });
  if (it == targets_.end())
    return net::error_reply(e.command_id(), pb::UNKNOWN_TARGET,
                            "remove_target.target_id: no target " + std::to_string(id));
  if (task_ && task_->target_id() == id)
    return net::error_reply(e.command_id(), pb::BUSY,
                            "target " + std::to_string(id) + " is being centred (cancel the task first)");
  targets_.erase(it);
  rebuild_tracker();
  pb::Reply r = net::ok_reply(e.command_id());
  *r.mutable_targets() = target_list();
  return r;
}

pb::Reply VisionNode::get_frames(const pb::Envelope& e) {
  const pb::GetFrames& g = e.get_frames();
  const int q = g.jpeg_quality() == 0 ? 80 : g.jpeg_quality();
  if (q < 1 || q > 100)
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "get_frames.jpeg_quality: must be 1-100");
  for (int v : g.views())
    if (v < 0 || size_t(v) >= cameras_->count())
      return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "get_frames.views: no view " + std::to_string(v));
  pb::Reply r = net::ok_reply(e.command_id());
  if (frame_ == 0 || frame_ <= g.after_frame()) {
    r.mutable_images()->set_frame(frame_);  // nothing newer yet: ask again
    return r;
  }
  // A view asked for by name whose camera is down is a failure naming it; all views: a "down" entry.
  for (int v : g.views())
    if (!latest_.status[size_t(v)].live) return net::error_reply(e.command_id(), pb::FAILED, down_reason(v));
  *r.mutable_images() = images({g.views().begin(), g.views().end()}, q, g.raw());
  return r;
}

pb::Reply VisionNode::set_pipeline(const pb::Envelope& e) {
  const pb::SetPipeline& s = e.set_pipeline();
  try {
    cameras_->set_pipeline(s.camera(), s.pipeline());
  } catch (const InputError& err) {
    log(std::string("set_pipeline refused: ") + err.what());
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, std::string("set_pipeline: ") + err.what());
  }
  log("camera " + options_.rig.cameras[size_t(s.camera())].name + ": pipeline '" + cameras_->pipeline(s.camera()) +
      "' (from client '" + e.client() + "')");
  return net::ok_reply(e.command_id());
}

std::variant<int, pb::Reply> VisionNode::task_target(const pb::Envelope& e, const std::string& what,
                                                     const std::string& part, bool by_id, int target_id) {
  if (by_id) {
    if (std::none_of(targets_.begin(), targets_.end(), [&](const Target& t) { return t.id == target_id; }))
      return net::error_reply(e.command_id(), pb::UNKNOWN_TARGET,
                              what + ".target_id: no target " + std::to_string(target_id));
    return target_id;
  }
  if (part.empty()) return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, what + ".part: empty");
  for (const Target& t : targets_)
    if (t.model.name == part) return t.id;
  try {
    return add_tracked(model_of_part(part), std::nullopt, 0);
  } catch (const InputError& err) {
    return net::error_reply(e.command_id(), pb::UNKNOWN_PART, err.what());
  }
}

pb::Reply VisionNode::center_target(const pb::Envelope& e) {
  const pb::CenterTarget& c = e.center_target();
  if (operator_in_control_)
    return net::error_reply(e.command_id(), pb::BUSY, "the operator has the stage (until the operator hands back)");
  if (task_) return net::error_reply(e.command_id(), pb::BUSY, "task " + task_->id() + " is running");
  if (c.tolerance_px() < 0 || c.timeout_s() < 0 || c.speed_um_s() < 0)
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT,
                            "center_target: tolerance_px, timeout_s and speed_um_s must not be negative");
  const auto id = task_target(e, "center_target", c.part(), c.by_id(), c.target_id());
  if (const pb::Reply* r = std::get_if<pb::Reply>(&id)) return *r;
  start_task(e.command_id(), c, std::get<int>(id));
  log("task " + e.command_id() + ": centring target " + std::to_string(std::get<int>(id)) + " (" + task_->part() +
      ") for client '" + e.client() + "'");
  return reply_with_task(e.command_id(), task_->running_status());
}

pb::Reply VisionNode::focus_target(const pb::Envelope& e) {
  const pb::FocusTarget& f = e.focus_target();
  if (operator_in_control_)
    return net::error_reply(e.command_id(), pb::BUSY, "the operator has the stage (until the operator hands back)");
  if (task_) return net::error_reply(e.command_id(), pb::BUSY, "task " + task_->id() + " is running");
  if (f.timeout_s() < 0)
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "focus_target.timeout_s: must not be negative");
  const auto id = task_target(e, "focus_target", f.part(), f.by_id(), f.target_id());
  if (const pb::Reply* r = std::get_if<pb::Reply>(&id)) return *r;
  pb::CenterTarget c;  // the task's request: the same part and timeout
  c.set_part(f.part());
  c.set_timeout_s(f.timeout_s());
  start_task(e.command_id(), c, std::get<int>(id), TaskKind::focus);
  log("task " + e.command_id() + ": focusing target " + std::to_string(std::get<int>(id)) + " (" + task_->part() +
      ") for client '" + e.client() + "'");
  return reply_with_task(e.command_id(), task_->running_status());
}

pb::Reply VisionNode::task_status(const pb::Envelope& e) {
  const std::string& id = e.get_task_status().task_id();
  if (task_ && (id.empty() || id == task_->id())) return reply_with_task(e.command_id(), task_->running_status());
  if (last_task_ && (id.empty() || id == last_task_->task_id())) return reply_with_task(e.command_id(), *last_task_);
  return net::error_reply(
      e.command_id(), pb::UNKNOWN_TASK,
      id.empty() ? "no task has run on this node" : "no task '" + id + "' here (or the node restarted)");
}

pb::Reply VisionNode::stream_frames(const pb::Envelope& e) {
  const pb::StreamFrames& s = e.stream_frames();
  if (!s.enable()) {
    stream_.reset();
    return net::ok_reply(e.command_id());
  }
  Stream st;
  st.views.assign(s.views().begin(), s.views().end());
  for (int v : st.views)
    if (v < 0 || size_t(v) >= cameras_->count())
      return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "stream_frames.views: no view " + std::to_string(v));
  st.quality = s.jpeg_quality() == 0 ? 80 : s.jpeg_quality();
  if (st.quality < 1 || st.quality > 100)
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "stream_frames.jpeg_quality: must be 1-100");
  // Bounded so that a period (1 / max_fps) and a lease are durations the
  // clock can hold (a rate of 1e-115 fps overflowed it, as the fuzzer found).
  if (s.max_fps() != 0 && !(s.max_fps() >= kMinStreamFps && s.max_fps() <= kMaxStreamFps))
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT,
                            "stream_frames.max_fps: " + std::to_string(s.max_fps()) + " is outside [" +
                                std::to_string(kMinStreamFps) + ", " + std::to_string(kMaxStreamFps) + "] (0: 10)");
  st.max_fps = s.max_fps() > 0 ? s.max_fps() : 10;
  if (!(s.lease_s() >= 0 && s.lease_s() <= kMaxStreamLease_s))
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT,
                            "stream_frames.lease_s: " + std::to_string(s.lease_s()) + " is outside [0, " +
                                std::to_string(kMaxStreamLease_s) + "] s (0: 10)");
  st.raw = s.raw();
  st.until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(s.lease_s() > 0 ? s.lease_s() : 10));
  st.next = Clock::now();
  stream_ = std::move(st);
  return net::ok_reply(e.command_id());
}

pb::Reply VisionNode::cancel_task_request(const pb::Envelope& e) {
  if (!task_) return net::error_reply(e.command_id(), pb::UNKNOWN_TASK, "no task is running");
  const std::string why = e.cancel_task().reason();
  cancel_task("cancelled by client '" + e.client() + "'" + (why.empty() ? "" : ": " + why));
  return reply_with_task(e.command_id(), *last_task_);
}

pb::Reply VisionNode::take_over(const pb::Envelope& e) {
  operator_in_control_ = true;
  pb::Reply r = net::ok_reply(e.command_id());
  if (task_) {
    // Kept to resume on hand-back: the same request, for the same target (a
    // focus is not resumed: the operator may have moved the z).
    const auto* centring = dynamic_cast<const CenterTask*>(task_.get());
    const auto* assembly = dynamic_cast<const AssembleTask*>(task_.get());
    if (centring && centring->spec().kind == TaskKind::center) {
      pb::CenterTarget* c = interrupted_.emplace().mutable_center_target();
      *c = centring->spec().request;
      c->set_part(task_->part());
      c->set_by_id(true);
      c->set_target_id(task_->target_id());
    } else if (assembly) {
      pb::AssembleTarget* a = interrupted_.emplace().mutable_assemble_target();
      a->set_part(task_->part());
      a->set_by_id(true);
      a->set_target_id(task_->target_id());
      a->set_x_um(assembly->spec().goal.center_um.x);
      a->set_y_um(assembly->spec().goal.center_um.y);
      a->set_angle_deg(assembly->spec().goal.angle_deg);
      a->set_timeout_s(assembly->spec().timeout_s);
    }
    const std::string why = e.take_over().reason();
    cancel_task("the operator took over" + (why.empty() ? "" : ": " + why));
    *r.mutable_task() = *last_task_;
  }
  log("the operator ('" + e.client() + "') took over the stage");
  return r;
}

pb::Reply VisionNode::hand_back(const pb::Envelope& e) {
  operator_in_control_ = false;
  log("the operator ('" + e.client() + "') handed the stage back");
  pb::Reply r = net::ok_reply(e.command_id());
  if (e.hand_back().resume() && interrupted_ && interrupted_->has_assemble_target() && last_task_ &&
      holds_part(*last_task_)) {
    // Started again, it would look for the part on the plate; the operator finishes this one by hand.
    r.set_reason("not resumed: the part is in the jaws (the assembly was taken over after the jaws closed on it)");
    log("task " + last_task_->task_id() + " not resumed: the part is in the jaws");
  } else if (e.hand_back().resume() && interrupted_ && !task_) {
    // The interrupted request again, as a new task under this command's id; a
    // target removed meanwhile is not resumed.
    pb::Envelope again = *interrupted_;
    again.set_command_id(e.command_id());
    again.set_client(e.client());
    const pb::Reply started = again.has_center_target() ? center_target(again) : assemble_target(again);
    if (started.ok() && task_) {
      log("task " + e.command_id() + ": resumes " + task_->kind_name() + " of " + task_->part());
      *r.mutable_task() = task_->running_status();
    }
  }
  interrupted_.reset();
  return r;
}

}  // namespace multiscope::nodes
