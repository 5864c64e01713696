#include "multiscope/sim/gripping.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/geometry/convex_overlap.h"
#include "multiscope/sim/shapes.h"

namespace multiscope::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

double wrap_half_turn(double a) {  // to (-90, 90]: a grip across a part does not tell its two ends apart
  a = std::fmod(a, 180.0);
  if (a <= -90) a += 180;
  if (a > 90) a -= 180;
  return a;
}

// World um <-> the gripper's frame (tips' midpoint at 0, jaws along -x, closing along y).
cv::Point2d to_gripper(const Gripper& g, cv::Point2d w) {
  const double a = g.angle_deg * kPi / 180, c = std::cos(a), s = std::sin(a);
  const cv::Point2d d = w - cv::Point2d(g.x_um, g.y_um);
  return {c * d.x - s * d.y, s * d.x + c * d.y};  // the inverse of world_from_local's turn
}
cv::Point2d from_gripper(const Gripper& g, cv::Point2d p) {
  return apply(world_from_local({g.x_um, g.y_um}, g.angle_deg), p);
}

// A solid piece of a part: its footprint (world um) and the world height of its top.
struct Piece {
  Polygon footprint;
  double top_z_um = 0;
};

// The body and the two rows of leads (each row as one band), in world um.
std::vector<Piece> part_pieces(const PlacedPart& p, cv::Point3d stage_um) {
  const PartSpec& s = p.spec;
  const cv::Matx23d m = world_from_local({p.x_um + stage_um.x, p.y_um + stage_um.y}, p.angle_deg);
  auto quad = [&](double x0, double y0, double x1, double y1) {
    return Polygon{apply(m, {x0, y0}), apply(m, {x1, y0}), apply(m, {x1, y1}), apply(m, {x0, y1})};
  };
  const double base = p.z_um - stage_um.z, hl = s.length_um / 2, hw = s.width_um / 2, ll = s.lead_length_um;
  std::vector<Piece> out{{quad(-hl, -hw, hl, hw), base + s.height_um}};
  if (ll > 0 && s.lead_height_fraction > 0) {
    const double lead_top = base + s.lead_height_fraction * s.height_um;
    out.push_back({quad(-hl, -hw - ll, hl, -hw), lead_top});
    out.push_back({quad(-hl, hw, hl, hw + ll), lead_top});
  }
  return out;
}

std::vector<Polygon> jaw_footprints(const Gripper& g) {
  const cv::Matx23d m = world_from_local({g.x_um, g.y_um}, g.angle_deg);
  std::vector<Polygon> out;
  for (const Polygon& jaw : gripper_shape(g).silhouette) {
    Polygon w;
    for (const auto& q : jaw) w.push_back(apply(m, q));
    out.push_back(std::move(w));
  }
  return out;
}

// Does a jaw (underside at g.z_um, thickness t) occupy space the part does?
bool jaw_hits(const Gripper& g, double thickness_um, const PlacedPart& p, cv::Point3d stage_um) {
  const double base = p.z_um - stage_um.z;
  const std::vector<Polygon> jaws = jaw_footprints(g);
  for (const Piece& piece : part_pieces(p, stage_um)) {
    if (g.z_um >= piece.top_z_um || g.z_um + thickness_um <= base) continue;
    for (const Polygon& jaw : jaws)
      if (geometry::convex_overlap(jaw, piece.footprint)) return true;
  }
  return false;
}

}  // namespace

std::string to_string(GripEventKind k) {
  switch (k) {
    case GripEventKind::grasped:
      return "grasped";
    case GripEventKind::released:
      return "released";
    case GripEventKind::pushed:
      return "pushed";
    case GripEventKind::slipped:
      return "slipped";
    case GripEventKind::hit_plate:
      break;
  }
  return "hit_plate";
}

GrippingWorld::GrippingWorld(Scene scene, GripperMount mount, GripRules rules)
    : scene_(std::move(scene)), mount_(mount), rules_(rules) {
  if (!scene_.gripper) scene_.gripper = Gripper{};
  validate(scene_);
  const bool ok = std::isfinite(mount.origin_um.x) && std::isfinite(mount.origin_um.y) &&
                  std::isfinite(mount.z_origin_um) && std::isfinite(mount.wrist_offset_deg) &&
                  rules.jaw_thickness_um > 0 && rules.min_engagement_um > 0 && rules.min_overlap_um > 0 &&
                  rules.square_tolerance_deg >= 0 && rules.release_margin_um > 0 && rules.push_clearance_um >= 0 &&
                  std::isfinite(rules.push_turn_deg);
  if (!ok) throw InputError("gripping: the mount must be finite and the grip rules' sizes positive");
}

Gripper GrippingWorld::gripper_at(const stage::StagePosition& arm, double wrist_deg, double width_um) const {
  Gripper g = *scene_.gripper;
  g.x_um = mount_.origin_um.x + arm.x_um;
  g.y_um = mount_.origin_um.y + arm.y_um;
  g.z_um = mount_.z_origin_um + arm.z_um;
  g.angle_deg = wrist_deg + mount_.wrist_offset_deg;
  g.opening_um = width_um;
  return g;
}

void GrippingWorld::displace(int part, cv::Point2d d_um, double turn_deg) {
  if (part < 0 || part >= int(scene_.parts.size())) throw InputError("gripping: no part " + std::to_string(part));
  if (hold_ && hold_->part == part) throw InputError("gripping: part " + std::to_string(part) + " is held");
  PlacedPart& p = scene_.parts[size_t(part)];
  p.x_um += d_um.x, p.y_um += d_um.y, p.angle_deg += turn_deg;
}

std::optional<int> GrippingWorld::held() const {
  if (!hold_) return std::nullopt;
  return hold_->part;
}

std::optional<GrippingWorld::Between> GrippingWorld::between(const Gripper& g, cv::Point3d stage_um) const {
  std::optional<Between> best;
  double best_offset = 1e300;
  for (size_t i = 0; i < scene_.parts.size(); ++i) {
    const PlacedPart& p = scene_.parts[i];
    const PartSpec& s = p.spec;
    const cv::Point2d c = to_gripper(g, {p.x_um + stage_um.x, p.y_um + stage_um.y});
    const double turn = wrap_half_turn(p.angle_deg - g.angle_deg), t = turn * kPi / 180;
    const double ca = std::abs(std::cos(t)), sa = std::abs(std::sin(t)), hl = s.length_um / 2, hw = s.width_um / 2;
    const double along = hl * ca + hw * sa;  // the part's half extent along the jaws
    const double overlap = std::min(0.0, c.x + along) - std::max(-g.jaw_length_um, c.x - along);
    const double base = p.z_um - stage_um.z, top = base + s.height_um;
    const double lead_top = base + s.lead_height_fraction * s.height_um;
    const double engaged = std::min(top, g.z_um + rules_.jaw_thickness_um) - std::max(g.z_um, base);
    if (overlap < rules_.min_overlap_um || engaged <= 0) continue;
    // Below the leads' top the jaws close on the leads, above it on the body.
    const bool on_leads = s.lead_length_um > 0 && g.z_um < lead_top;
    const double across = hl * sa + (hw + (on_leads ? s.lead_length_um : 0)) * ca;
    if (std::abs(c.y) >= g.opening_um / 2) continue;  // its centre not inside the opening: under a jaw or outside
    if (std::abs(c.y) < best_offset)
      best_offset = std::abs(c.y), best = Between{int(i), 2 * across, turn, engaged < rules_.min_engagement_um};
  }
  return best;
}

double GrippingWorld::contact_width_um(const stage::StagePosition& arm) const {
  if (hold_) return hold_->width_um;
  const Gripper& last = *scene_.gripper;
  const std::optional<Between> b =
      between(gripper_at(arm, last.angle_deg - mount_.wrist_offset_deg, last.opening_um), stage_um_);
  return b ? b->width_um : 0.0;
}

std::vector<GripEvent> GrippingWorld::update(const Gripper& moved, cv::Point3d stage_um) {
  std::vector<GripEvent> events;
  Gripper g = moved;
  const double plate_z = -stage_um.z;
  const bool below = g.z_um < plate_z;
  if (below) g.z_um = plate_z;  // the plate stops the jaws
  if (below && !on_plate_)
    events.push_back({GripEventKind::hit_plate, -1,
                      "the jaws were driven " + std::to_string(plate_z - moved.z_um) + " um into the plate"});
  on_plate_ = below;
  stage_um_ = stage_um;
  // Jaws closing where they are: the one that meets a part first shoves it towards the middle.
  const Gripper& prev = *scene_.gripper;
  const bool closing = g.opening_um < prev.opening_um && std::abs(g.z_um - prev.z_um) < 1e-6;
  int centred = -1;
  if (hold_) {
    carry(g, stage_um, events);
  } else if (const std::optional<Between> b = between(g, stage_um)) {
    if (closing) centre_between(g, stage_um, *b), centred = b->part;
    if (g.opening_um <= b->width_um + 1e-6) grasp(g, stage_um, *b, events);
  }
  push_aside(g, stage_um, centred, events);
  scene_.gripper = g;
  return events;
}

void GrippingWorld::grasp(const Gripper& g, cv::Point3d stage_um, const Between& b, std::vector<GripEvent>& events) {
  PlacedPart& p = scene_.parts[size_t(b.part)];
  const cv::Point2d c = to_gripper(g, {p.x_um + stage_um.x, p.y_um + stage_um.y});
  Hold h;
  h.part = b.part;
  h.width_um = b.width_um;
  const bool askew = std::abs(b.turn_deg) > rules_.square_tolerance_deg;
  h.insecure = askew || b.shallow;
  // Parallel jaws centre the part between them and, within the tolerance, square it to them.
  h.offset_um = {c.x, 0.0};
  h.turn_deg = (p.angle_deg - g.angle_deg) - (askew ? 0.0 : b.turn_deg);
  h.drop_um = g.z_um - (p.z_um - stage_um.z);
  hold_ = h;
  carry(g, stage_um, events);
  events.push_back({GripEventKind::grasped, b.part,
                    "closed at " + std::to_string(b.width_um) + " um" + (askew ? ", askew" : "") +
                        (b.shallow ? ", too little of its side between the jaws" : "")});
}

void GrippingWorld::carry(const Gripper& g, cv::Point3d stage_um, std::vector<GripEvent>& events) {
  const int i = hold_->part;
  PlacedPart& p = scene_.parts[size_t(i)];
  if (g.opening_um > hold_->width_um + rules_.release_margin_um) {
    p.z_um = 0;  // let go: it lands on the plate where it is
    hold_.reset();
    events.push_back({GripEventKind::released, i, ""});
    return;
  }
  const cv::Point2d w = from_gripper(g, hold_->offset_um);
  p.x_um = w.x - stage_um.x;
  p.y_um = w.y - stage_um.y;
  p.angle_deg = g.angle_deg + hold_->turn_deg;
  p.z_um = std::max(0.0, g.z_um - hold_->drop_um + stage_um.z);  // lowered onto the plate, it rests there
  if (hold_->insecure && p.z_um > 1.0) {
    p.z_um = 0;
    hold_.reset();
    events.push_back({GripEventKind::slipped, i, "held askew or barely, it slipped out when lifted"});
  }
}

void GrippingWorld::centre_between(const Gripper& g, cv::Point3d stage_um, const Between& b) {
  PlacedPart& p = scene_.parts[size_t(b.part)];
  const cv::Point2d c = to_gripper(g, {p.x_um + stage_um.x, p.y_um + stage_um.y});
  const double room = std::max(0.0, g.opening_um / 2 - b.width_um / 2);  // how far off the middle it still fits
  if (std::abs(c.y) <= room) return;
  const cv::Point2d w = from_gripper(g, {c.x, c.y > 0 ? room : -room});
  p.x_um = w.x - stage_um.x, p.y_um = w.y - stage_um.y;
}

void GrippingWorld::push_aside(const Gripper& g, cv::Point3d stage_um, int spared, std::vector<GripEvent>& events) {
  for (size_t i = 0; i < scene_.parts.size(); ++i) {
    if ((hold_ && hold_->part == int(i)) || int(i) == spared) continue;
    PlacedPart& p = scene_.parts[i];
    if (!jaw_hits(g, rules_.jaw_thickness_um, p, stage_um)) continue;
    // Out of the jaw's way across the jaws, to the side of the jaw it is on.
    const cv::Point2d c = to_gripper(g, {p.x_um + stage_um.x, p.y_um + stage_um.y});
    const double side = c.y >= 0 ? 1.0 : -1.0;
    const cv::Point2d dir = from_gripper(g, {0, side}) - from_gripper(g, {0, 0});
    const cv::Point2d start(p.x_um, p.y_um);
    p.angle_deg += side * rules_.push_turn_deg;  // turned as it is shoved, then clear of the jaw
    for (int k = 0; k < 1000 && jaw_hits(g, rules_.jaw_thickness_um, p, stage_um); ++k)
      p.x_um += 10 * dir.x, p.y_um += 10 * dir.y;
    p.x_um += rules_.push_clearance_um * dir.x, p.y_um += rules_.push_clearance_um * dir.y;
    const double moved = cv::norm(cv::Point2d(p.x_um, p.y_um) - start);
    events.push_back({GripEventKind::pushed, int(i), "displaced " + std::to_string(moved) + " um"});
  }
}

}  // namespace multiscope::sim
