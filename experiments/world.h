#pragma once
// What every experiment runs on: a rig (its cameras rendered by the built-in
// simulator, each through its own noise-exclusion pipeline), the geometry the
// vision believes (nominal, or measured by calibration first, as a lab would),
// the simulator's true geometry (only to score results), and the parts
// catalogue: a model per part taught from a render of that part alone.
#include <cstdint>
#include <string>
#include <vector>

#include "multiscope/camera/camera_set.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/stage/stage.h"
#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::experiments {

enum class Calibrate { automatic, yes, no };
Calibrate calibrate_from_string(const std::string& s);  // "auto", "yes", "no"; InputError otherwise

struct RigSetup {
  std::string rig = "realistic";  // preset name or rig JSON file; its cameras must be "sim"
  // automatic: calibrate unless every camera is marked calibrated or the rig
  // is the paper preset (whose nominal geometry is the paper's exact optics).
  Calibrate calibrate = Calibrate::automatic;
  uint64_t seed = 1;  // plate texture and noise
};

struct ExperimentRig {
  rig::RigConfig rig;
  sim::OpticsPreset optics;  // what the "sim" cameras render
  // The bare plate under those optics, built once: every scene of the rig is
  // this with other objects (building a simulator renders its plate caches).
  std::optional<sim::MicroscopeSimulator> plate;
  std::vector<geometry::ViewGeometry> views;       // what the vision uses
  std::vector<geometry::ViewGeometry> true_views;  // the simulator's, for scoring only
  bool calibrated = false;
  double calibration_s = 0;  // wall time spent calibrating
  uint64_t seed = 1;
  // Ratio of view v's magnification to view 0's by the vision's geometry.
  double expected_ratio(size_t v) const { return views[0].um_per_px() / views[v].um_per_px(); }
  double true_ratio(size_t v) const { return true_views[0].um_per_px() / true_views[v].um_per_px(); }
};

// Loads the rig and calibrates it (on a bare plate) when asked. Throws
// InputError for a rig whose cameras are not the simulator's.
ExperimentRig make_rig(const RigSetup& setup);

// The rig's simulator with these objects on its plate (cheap: shares the plate).
sim::MicroscopeSimulator simulator_with(const ExperimentRig& rig, std::vector<sim::PlacedPart> parts,
                                        std::optional<sim::Gripper> gripper = std::nullopt);

// The rig's cameras as the vision reads them (rig::open_rig_cameras): they
// render `simulator` where `stage` says the stage is, at frame indices
// first_frame, first_frame + 1, ..., each through its camera's pipeline.
camera::CameraSet sim_cameras(const ExperimentRig& rig, sim::MicroscopeSimulator simulator,
                              stage::StagePositionFn stage, uint64_t first_frame = 1);

// Filtered views of the next capture (the cameras' frame index advances).
std::vector<cv::Mat> capture_views(camera::CameraSet& cameras);

// An IC like the paper's, of a given marking seed, placed on the plate.
sim::PlacedPart ic_part(uint64_t marking_seed, cv::Point2d plate_um, double angle_deg);

// The scene of an experiment: the rig's plate (seeded) with these parts.
sim::Scene scene_with(const ExperimentRig& rig, std::vector<sim::PlacedPart> parts,
                      std::optional<sim::Gripper> gripper = std::nullopt);

// Teaches a part's models in every view: the part alone at the plate origin,
// angle 0, stage at the origin (its z at stage_z_um: where the part will be
// looked at, in focus or not); `exposures` frames averaged (less noise in
// the model, as a lab would grab several).
track::TargetModel teach_part(const ExperimentRig& rig, const sim::PartSpec& spec, int exposures = 4,
                              double stage_z_um = 0);

// Teaches the gripper's model: the last 700 um of both jaws and a thin band
// of plate along their edges, but not the gap between them (the plate moves
// there); its point is the midpoint between the tips.
track::TargetModel teach_gripper(const ExperimentRig& rig, const sim::Gripper& gripper);

// Teaches the two jaws as targets of their own (track/gripper_path.h): each
// the last 400 um of one jaw with 150 um of plate past its tip and 60 um
// along its outer side (none inside: that is where the part is), its point
// the inner corner of its tip. [0] is the jaw on the gripper's +y side.
std::vector<track::TargetModel> teach_jaws(const ExperimentRig& rig, const sim::Gripper& gripper);

// The part's outline (body and leads) as a world-um rotated rectangle.
cv::RotatedRect part_region_um(const sim::PartSpec& spec, cv::Point2d center_um, double angle_deg);

}  // namespace multiscope::experiments
