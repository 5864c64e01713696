#include "sim_stage_world.h"

#include "experiments/assembly_runs.h"

namespace multiscope::cli {

namespace {

class GrippingStageWorld : public nodes::StageWorld {
 public:
  GrippingStageWorld(sim::Scene scene, sim::GripperMount mount) : world_(std::move(scene), mount) {}

  double contact_width_um(const stage::StagePosition& arm) const override { return world_.contact_width_um(arm); }

  std::vector<std::string> update(const stage::StagePosition& s, const nodes::ArmPose& arm) override {
    const sim::Gripper g = world_.gripper_at(arm.position, arm.wrist_deg, arm.jaw_width_um);
    std::vector<std::string> lines;
    for (const sim::GripEvent& e : world_.update(g, {s.x_um, s.y_um, s.z_um}))
      lines.push_back(sim::to_string(e.kind) + (e.part >= 0 ? " part " + std::to_string(e.part) : "") +
                      (e.detail.empty() ? "" : ": " + e.detail));
    return lines;
  }

  net::pb::SimWorld state() const override {
    net::pb::SimWorld w;
    const sim::Scene& sc = world_.scene();
    const std::optional<int> held = world_.held();
    for (size_t i = 0; i < sc.parts.size(); ++i) {
      net::pb::SimPart* p = w.add_parts();
      p->set_index(int(i));
      p->set_x_um(sc.parts[i].x_um), p->set_y_um(sc.parts[i].y_um), p->set_angle_deg(sc.parts[i].angle_deg);
      p->set_z_um(sc.parts[i].z_um);
      p->set_held(held && *held == int(i));
    }
    if (sc.gripper) {
      net::pb::SimGripper* g = w.mutable_gripper();
      g->set_x_um(sc.gripper->x_um), g->set_y_um(sc.gripper->y_um), g->set_z_um(sc.gripper->z_um);
      g->set_angle_deg(sc.gripper->angle_deg), g->set_opening_um(sc.gripper->opening_um);
    }
    return w;
  }

 private:
  sim::GrippingWorld world_;
};

}  // namespace

std::shared_ptr<nodes::StageWorld> gripping_stage_world(sim::Scene scene, sim::GripperMount mount) {
  if (!scene.gripper) scene.gripper = sim::Gripper{};
  return std::make_shared<GrippingStageWorld>(std::move(scene), mount);
}

void RenderedWorld::apply(const net::pb::SimWorld& w) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!known_) parts_ = base_.scene().parts, gripper_ = base_.scene().gripper.value_or(sim::Gripper{});
  known_ = true;
  for (const net::pb::SimPart& p : w.parts()) {
    if (p.index() < 0 || p.index() >= int(parts_.size())) continue;  // another scene's part: not ours to draw
    sim::PlacedPart& q = parts_[size_t(p.index())];
    q.x_um = p.x_um(), q.y_um = p.y_um(), q.angle_deg = p.angle_deg(), q.z_um = p.z_um();
  }
  if (w.has_gripper()) {
    const net::pb::SimGripper& g = w.gripper();
    gripper_->x_um = g.x_um(), gripper_->y_um = g.y_um(), gripper_->z_um = g.z_um();
    gripper_->angle_deg = g.angle_deg(), gripper_->opening_um = g.opening_um();
  }
}

sim::MicroscopeSimulator RenderedWorld::simulator() const {
  std::lock_guard<std::mutex> lock(mu_);
  if (!known_) return base_;
  return base_.with_objects(parts_, gripper_);
}

nodes::AssemblySetup simulated_assembly_setup(const std::string& rig_spec, const rig::RigConfig& rig, uint64_t seed) {
  experiments::RigSetup rs;
  rs.rig = rig_spec;
  rs.calibrate = experiments::Calibrate::no;  // the geometry the node tracks with
  rs.seed = seed;
  const experiments::ExperimentRig er = experiments::make_rig(rs);
  sim::Gripper jaws;
  jaws.opening_um = 960;  // open wider than the IC's leads, as the assembly approaches
  nodes::AssemblySetup s;
  s.jaw_models = experiments::teach_jaw_sets(er, jaws, sim::PlacedPart{}.spec);
  s.mount_z_origin_um = rig.mount_z_origin_um;
  s.mount_origin_um = rig.mount_origin_um;
  s.focus = experiments::has_depth_of_field(er);
  return s;
}

}  // namespace multiscope::cli
