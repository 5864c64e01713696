// The vision node's targets: the list, the parts they come from, and how a
// tracker is seeded with them (where the loop last saw each, or to be found).
#include <algorithm>

#include "multiscope/common/error.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/nodes/vision_node.h"

namespace multiscope::nodes {

namespace pb = net::pb;

pb::TargetList VisionNode::target_list() const {
  pb::TargetList l;
  for (const Target& t : targets_) {
    if (const pb::TargetState* s = last_state(t.id)) {
      *l.add_targets() = *s;
    } else {  // added since the last frame
      pb::TargetState* s2 = l.add_targets();
      s2->set_id(t.id);
      s2->set_name(t.model.name);
    }
  }
  return l;
}

const pb::TargetState* VisionNode::last_state(int target_id) const {
  const auto it = std::find_if(last_states_.begin(), last_states_.end(),
                               [&](const pb::TargetState& s) { return s.id() == target_id; });
  return it == last_states_.end() ? nullptr : &*it;
}

void VisionNode::seed(track::MultiViewTracker& tracker, const Target& t) const {
  const pb::TargetState* s = last_state(t.id);
  if (s && s->tracked())
    tracker.add_target(t.model, cv::Point2d(s->x_um(), s->y_um()), s->angle_deg());
  else if (t.near_um)
    tracker.add_target_near(t.model, *t.near_um, t.near_radius_um);
  else
    tracker.add_target(t.model);
}

track::TargetModel VisionNode::model_of_part(const std::string& part) const {
  const db::PartsDb parts = db::PartsDb::open(options_.parts_db, db::PartsDb::Access::read_only);
  const std::optional<db::Part> p = parts.find(part);
  if (!p) throw InputError("part '" + part + "' is not in the parts database " + options_.parts_db);
  return db::to_target_model(*p, views_);
}

int VisionNode::add_tracked(track::TargetModel model, std::optional<cv::Point2d> near_um, double radius_um) {
  Target t;
  t.id = next_target_id_++;
  t.near_um = near_um;
  t.near_radius_um = radius_um;
  t.model = std::move(model);
  seed(*tracker_, t);  // a new target has no last state: it is to be acquired
  targets_.push_back(std::move(t));
  return targets_.back().id;
}

void VisionNode::rebuild_tracker() {
  // The tracker cannot forget a target; a new one starts the others where they were.
  auto fresh = std::make_unique<track::MultiViewTracker>(views_);
  std::vector<pb::TargetState> states;
  for (const Target& t : targets_) {
    seed(*fresh, t);
    const pb::TargetState* s = last_state(t.id);
    if (s && s->tracked()) {
      states.push_back(*s);
    } else {
      pb::TargetState blank;
      blank.set_id(t.id);
      blank.set_name(t.model.name);
      states.push_back(blank);
    }
  }
  tracker_ = std::move(fresh);
  last_states_ = std::move(states);
}

}  // namespace multiscope::nodes
