#pragma once
// What the gripper does to the parts: the simulator's mechanics of a grip.
// The world is told where the jaws are (from the manipulator: arm xyz, wrist
// angle, jaw width) and where the stage is, and answers what happened:
//   - closing jaws that meet a part between them shove it towards the middle;
//   - jaws closed across a part's width, at a height between the leads' top
//     and the body's top, with the part squared to them: the part is held
//     (centred between the jaws and squared, as parallel jaws do) and moves
//     with the gripper until the jaws open again;
//   - opened, it is released and lands on the plate where it was let go;
//   - a jaw that comes down on a part, or runs into it below its top, pushes
//     it out of its way (displaced and turned: a failure the vision must see);
//   - a part gripped more than `square_tolerance_deg` askew, or by less
//     than `min_engagement_um` of its side, stops the jaws but slips out
//     when lifted;
//   - jaws driven below the plate are stopped there (reported).
// Plain, single-threaded and deterministic; poses as in scene.h (parts on the
// plate, the gripper in the world).
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "multiscope/sim/scene.h"
#include "multiscope/stage/stage.h"

namespace multiscope::sim {

// Where the gripper is for an arm position: the jaws' tip midpoint at
// origin + arm (x, y), their underside at z_origin + arm z (world um).
struct GripperMount {
  cv::Point2d origin_um{0, 0};
  double z_origin_um = -1000;   // the arm's z 0 reaches 1 mm below the plate's home height
  double wrist_offset_deg = 0;  // the jaws' world angle less the wrist's reading (its zero is not the world's)
};

struct GripRules {
  double jaw_thickness_um = 250;    // the jaws' height, up from their underside
  double min_engagement_um = 60;    // of the side the jaws must cover to hold it (less: it slips)
  double min_overlap_um = 200;      // of the part's length between the jaws (along them)
  double square_tolerance_deg = 8;  // held askew by more than this, it slips out too
  double release_margin_um = 5;     // jaws this much wider than the part: it is let go
  double push_clearance_um = 20;    // how far past the jaw a pushed part ends
  double push_turn_deg = 4;         // and how much a push turns it
};

enum class GripEventKind { grasped, released, pushed, slipped, hit_plate };
std::string to_string(GripEventKind k);

struct GripEvent {
  GripEventKind kind = GripEventKind::grasped;
  int part = -1;  // index into the scene's parts (-1: none, hit_plate)
  std::string detail;
};

class GrippingWorld {
 public:
  // scene.gripper gives the jaws' shape (a default one if absent). Validates (InputError).
  explicit GrippingWorld(Scene scene, GripperMount mount = {}, GripRules rules = {});

  // The gripper for the manipulator's state (shape from the scene's gripper).
  Gripper gripper_at(const stage::StagePosition& arm_um, double wrist_deg, double jaw_width_um) const;
  // The width at which closing jaws would meet what is between them, 0 for
  // nothing (for SimulatedManipulator::set_contact): the gripper as last
  // updated, at the arm's position given.
  double contact_width_um(const stage::StagePosition& arm_um) const;
  // The gripper moved to g with the stage at stage_um (x, y, z): carries,
  // grasps, releases and pushes, and says what happened.
  std::vector<GripEvent> update(const Gripper& g, cv::Point3d stage_um);

  // Something other than the jaws moves a part on the plate (a bump, a neighbour): InputError for a bad index
  // or a held part.
  void displace(int part, cv::Point2d d_um, double turn_deg);

  const Scene& scene() const { return scene_; }  // the parts where they are now, the gripper as last updated
  std::optional<int> held() const;
  const GripperMount& mount() const { return mount_; }
  const GripRules& rules() const { return rules_; }

 private:
  struct Hold {
    int part = -1;
    cv::Point2d offset_um;  // the part's centre in the gripper's frame
    double turn_deg = 0;    // its angle less the gripper's
    double drop_um = 0;     // the jaws' underside less the part's base
    double width_um = 0;    // the width the jaws closed on
    bool insecure = false;  // askew or barely engaged: it slips out when lifted
  };
  struct Between {
    int part = -1;
    double width_um = 0;   // where closing jaws meet it
    double turn_deg = 0;   // the part's angle less the gripper's, in (-90, 90]
    bool shallow = false;  // the jaws cover less of its side than they need to hold it
  };
  std::optional<Between> between(const Gripper& g, cv::Point3d stage_um) const;
  void carry(const Gripper& g, cv::Point3d stage_um, std::vector<GripEvent>& events);
  void grasp(const Gripper& g, cv::Point3d stage_um, const Between& b, std::vector<GripEvent>& events);
  void centre_between(const Gripper& g, cv::Point3d stage_um, const Between& b);
  // Pushes every part a jaw runs into, but the held one and `spared` (the one closing jaws are centring).
  void push_aside(const Gripper& g, cv::Point3d stage_um, int spared, std::vector<GripEvent>& events);

  Scene scene_;
  GripperMount mount_;
  GripRules rules_;
  std::optional<Hold> hold_;
  cv::Point3d stage_um_{0, 0, 0};  // as last updated
  bool on_plate_ = false;          // the jaws were stopped by the plate at the last update
};

}  // namespace multiscope::sim
