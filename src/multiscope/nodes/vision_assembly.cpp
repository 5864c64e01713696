// The vision node's assembly: the AssembleTarget request, its task, and the
// simulator's truth of a finished one.
#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/nodes/vision_node.h"

namespace multiscope::nodes {

namespace pb = net::pb;

namespace {
bool within(double v, double lo, double hi) { return v >= lo && v <= hi; }
}  // namespace

bool holds_part(const pb::TaskStatus& s) {
  bool held = false;
  for (const pb::AssemblyLeg& l : s.legs()) {
    if (l.name() == "close" && l.ok()) held = true;
    if ((l.name() == "release" || l.name() == "put_down") && l.ok()) held = false;
  }
  // A leg cut short while closing or after: the jaws may be on the part.
  return held || s.leg() == "close";
}

pb::Reply VisionNode::assemble_target(const pb::Envelope& e) {
  const pb::AssembleTarget& a = e.assemble_target();
  const auto refuse = [&](pb::ErrorCode code, const std::string& why) {
    return net::error_reply(e.command_id(), code, "assemble_target: " + why);
  };
  if (operator_in_control_) return refuse(pb::BUSY, "the operator has the stage (until the operator hands back)");
  if (task_) return refuse(pb::BUSY, "task " + task_->id() + " is running");
  if (!(within(a.timeout_s(), 0, 3600))) return refuse(pb::BAD_ARGUMENT, "timeout_s: must be 0 to 3600 s");
  control::AssemblyGoal goal{{a.x_um(), a.y_um()}, a.angle_deg()};
  if (!a.site().empty()) {
    try {
      const rig::AssemblySite& s = options_.rig.site(a.site());
      goal = {{s.x_um, s.y_um}, s.angle_deg};
    } catch (const InputError& err) {
      return refuse(pb::BAD_ARGUMENT, std::string("site: ") + err.what());
    }
  }
  if (!std::isfinite(goal.center_um.x) || !std::isfinite(goal.center_um.y) || !within(goal.angle_deg, -360, 360))
    return refuse(pb::BAD_ARGUMENT, "the goal must be finite x_um, y_um and an angle_deg within +-360");
  // The stage brings the goal under the high zoom, whose centre is the world origin: it must reach -goal.
  const stage::StageTravel& t = options_.rig.stage;
  if (!t.contains(-goal.center_um.x, -goal.center_um.y))
    return refuse(pb::BAD_ARGUMENT, "the goal (" + std::to_string(goal.center_um.x) + ", " +
                                        std::to_string(goal.center_um.y) +
                                        ") um is where the stage cannot bring it under the high zoom (travel x " +
                                        std::to_string(t.x_min_um) + " to " + std::to_string(t.x_max_um) + ", y " +
                                        std::to_string(t.y_min_um) + " to " + std::to_string(t.y_max_um) + " um)");
  if (!options_.assembly)
    return refuse(pb::FAILED, "this vision node has no jaw models (it was not set up to assemble)");
  const auto id = task_target(e, "assemble_target", a.part(), a.by_id(), a.target_id());
  if (const pb::Reply* r = std::get_if<pb::Reply>(&id)) return *r;
  try {
    start_assembly(e.command_id(), a, std::get<int>(id), goal);
  } catch (const InputError& err) {
    return refuse(pb::UNKNOWN_PART, err.what());
  }
  log("task " + e.command_id() + ": assembling target " + std::to_string(std::get<int>(id)) + " (" + task_->part() +
      ") to (" + std::to_string(goal.center_um.x) + ", " + std::to_string(goal.center_um.y) + ") um, " +
      std::to_string(goal.angle_deg) + " deg for client '" + e.client() + "'");
  pb::Reply r = net::ok_reply(e.command_id());
  *r.mutable_task() = task_->running_status();
  return r;
}

void VisionNode::start_assembly(const std::string& task_id, const pb::AssembleTarget& request, int target_id,
                                const control::AssemblyGoal& goal) {
  const auto it = std::find_if(targets_.begin(), targets_.end(), [&](const Target& t) { return t.id == target_id; });
  const db::PartsDb parts = db::PartsDb::open(options_.parts_db, db::PartsDb::Access::read_only);
  const db::Part part = parts.get(it->model.name);
  if (!part.shape)
    throw InputError("part '" + part.name + "' has no heights in " + options_.parts_db +
                     " (parts add --height-um ...): the grip's height is not known");
  AssembleTaskSpec spec;
  spec.id = task_id;
  spec.part = part.name;
  spec.target_id = target_id;
  spec.high_view = high_view_;
  spec.goal = goal;
  spec.timeout_s = request.timeout_s() > 0 ? request.timeout_s() : 300;
  spec.shape.name = part.name;
  spec.shape.outline_um = {part.size_um.width, part.shape->lead_span_um};
  spec.shape.body_width_um = part.size_um.height;
  spec.shape.top_um = part.shape->height_um;
  spec.shape.lead_top_um = part.shape->lead_height_um;
  spec.part_model = it->model;
  spec.setup = *options_.assembly;
  spec.setup.options.frame_interval_s = 1.0 / options_.frame_rate_hz;
  spec.setup.options.centre.frame_interval_s = spec.setup.options.frame_interval_s;
  spec.setup.options.centre.speed_um_s = options_.rig.stage.max_speed_um_s;
  spec.autofocus.move.frame_interval_s = spec.setup.options.frame_interval_s;
  spec.autofocus.move.speed_um_s = options_.rig.stage.max_speed_um_s;
  spec.views = views_;
  for (const auto& c : options_.rig.cameras) spec.names.push_back(c.name);
  spec.stage = options_.stage;
  spec.travel = options_.rig.stage;
  spec.arm_travel = options_.rig.manipulator;
  // The task's own tracker: the part, then every other target as a part to keep clear of.
  auto tracker = std::make_unique<track::MultiViewTracker>(views_);
  seed(*tracker, *it);
  for (const Target& t : targets_)
    if (t.id != target_id) spec.others.push_back(int(spec.others.size()) + 1), seed(*tracker, t);
  task_ = std::make_unique<AssembleTask>(std::move(spec), std::move(tracker), task_frames_);
}

// The part nearest the goal in the stage node's simulated world: its pose against the goal.
void VisionNode::add_assembly_truth(pb::TaskStatus& s) const {
  if (!world_ || world_->parts_size() == 0) return;
  const cv::Point2d goal(s.goal_x_um(), s.goal_y_um());
  const pb::SimPart* best = nullptr;
  for (const pb::SimPart& p : world_->parts())
    if (!best ||
        cv::norm(cv::Point2d(p.x_um(), p.y_um()) - goal) < cv::norm(cv::Point2d(best->x_um(), best->y_um()) - goal))
      best = &p;
  s.set_truth_known(true);
  s.set_truth_error_um(cv::norm(cv::Point2d(best->x_um(), best->y_um()) - goal));
  s.set_truth_angle_error_deg(std::abs(std::remainder(best->angle_deg() - s.goal_angle_deg(), 360.0)));
}

}  // namespace multiscope::nodes
