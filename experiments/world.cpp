#include "world.h"

#include <chrono>
#include <cmath>

#include "multiscope/common/error.h"
#include "multiscope/rig/calibration.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/sim/shapes.h"
#include "multiscope/sim/sim_camera.h"
#include "multiscope/track/teach.h"

namespace multiscope::experiments {

Calibrate calibrate_from_string(const std::string& s) {
  if (s == "auto") return Calibrate::automatic;
  if (s == "yes") return Calibrate::yes;
  if (s == "no") return Calibrate::no;
  throw InputError("calibrate: '" + s + "' is not auto, yes or no");
}

ExperimentRig make_rig(const RigSetup& setup) {
  ExperimentRig e;
  e.rig = rig::load_rig(setup.rig);
  e.seed = setup.seed;
  for (const auto& c : e.rig.cameras)
    if (c.source != "sim")
      throw InputError("experiment: camera " + c.name + " is '" + c.source +
                       "': the experiments run on the built-in simulator (source \"sim\")");
  if (e.rig.simulator.empty()) throw InputError(setup.rig + ": the rig names no simulator preset");
  e.optics = sim::optics_preset(e.rig.simulator);
  e.plate.emplace(e.optics, scene_with(e, {}));
  e.true_views = e.plate->true_views();
  if (e.true_views.size() != e.rig.cameras.size())
    throw InputError(setup.rig + ": " + std::to_string(e.rig.cameras.size()) + " cameras, but the simulator '" +
                     e.rig.simulator + "' has " + std::to_string(e.true_views.size()));
  for (const auto& c : e.rig.cameras) e.views.push_back(c.geometry);
  bool all_calibrated = true;
  for (const auto& c : e.rig.cameras) all_calibrated = all_calibrated && c.calibrated;
  const bool calibrate = setup.calibrate == Calibrate::yes ||
                         (setup.calibrate == Calibrate::automatic && !all_calibrated && e.rig.name != "paper");
  if (calibrate) {
    const auto t0 = std::chrono::steady_clock::now();
    stage::StagePosition at;
    // Frame indices away from the experiments' own.
    camera::CameraSet cams = sim_cameras(
        e, *e.plate, [&at] { return at; }, 1u << 20);
    const rig::CaptureFn capture = [&](cv::Point2d stage_um) {
      at = {stage_um.x, stage_um.y, 0};
      return capture_views(cams);
    };
    const auto cal = rig::calibrate_views(e.rig, capture, rig::default_plan(e.rig));
    for (size_t v = 0; v < cal.size(); ++v) e.views[v] = cal[v].geometry;
    e.calibrated = true;
    e.calibration_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return e;
}

sim::MicroscopeSimulator simulator_with(const ExperimentRig& rig, std::vector<sim::PlacedPart> parts,
                                        std::optional<sim::Gripper> gripper) {
  if (!rig.plate) return sim::MicroscopeSimulator(rig.optics, scene_with(rig, std::move(parts), gripper));
  return rig.plate->with_objects(std::move(parts), gripper);
}

camera::CameraSet sim_cameras(const ExperimentRig& rig, sim::MicroscopeSimulator simulator,
                              stage::StagePositionFn stage, uint64_t first_frame) {
  return rig::open_rig_cameras(rig.rig, sim::camera_sources(std::move(simulator), std::move(stage), first_frame));
}

std::vector<cv::Mat> capture_views(camera::CameraSet& cameras) { return cameras.capture().filtered; }

sim::PlacedPart ic_part(uint64_t marking_seed, cv::Point2d plate_um, double angle_deg) {
  sim::PlacedPart p;
  p.spec.seed = marking_seed;
  p.x_um = plate_um.x, p.y_um = plate_um.y, p.angle_deg = angle_deg;
  return p;
}

sim::Scene scene_with(const ExperimentRig& rig, std::vector<sim::PlacedPart> parts,
                      std::optional<sim::Gripper> gripper) {
  sim::Scene s = sim::default_scene(rig.seed);
  s.parts = std::move(parts);
  s.gripper = gripper;
  return s;
}

cv::RotatedRect part_region_um(const sim::PartSpec& spec, cv::Point2d c, double angle_deg) {
  const double w = spec.width_um + 2 * spec.lead_length_um;
  // RotatedRect turns clockwise on screen; the part's angle counter-clockwise.
  return cv::RotatedRect(cv::Point2f(float(c.x), float(c.y)), cv::Size2f(float(spec.length_um), float(w)),
                         float(-angle_deg));
}

namespace {
// Each view's mean over one capture per stage position (frame indices
// first_frame, first_frame + 1, ...): sensor noise, and what moves between
// the positions, average out of a taught model.
std::vector<cv::Mat> mean_frames(const ExperimentRig& rig, const sim::MicroscopeSimulator& scene,
                                 const std::vector<cv::Point2d>& stage_um, uint64_t first_frame,
                                 double stage_z_um = 0) {
  stage::StagePosition at;
  camera::CameraSet cams = sim_cameras(
      rig, scene, [&at] { return at; }, first_frame);
  std::vector<cv::Mat> sum;
  for (size_t i = 0; i < stage_um.size(); ++i) {
    at = {stage_um[i].x, stage_um[i].y, stage_z_um};
    const auto f = capture_views(cams);
    if (sum.empty())
      for (const auto& m : f) sum.push_back(cv::Mat::zeros(m.size(), CV_32F));
    for (size_t v = 0; v < f.size(); ++v) cv::add(sum[v], f[v], sum[v], cv::noArray(), CV_32F);
  }
  std::vector<cv::Mat> frames;
  for (auto& s : sum) {
    cv::Mat m;
    s.convertTo(m, CV_8U, 1.0 / double(stage_um.size()));
    frames.push_back(m);
  }
  return frames;
}
}  // namespace

track::TargetModel teach_part(const ExperimentRig& rig, const sim::PartSpec& spec, int exposures, double stage_z_um) {
  sim::PlacedPart p;
  p.spec = spec;
  const std::vector<cv::Mat> frames =
      mean_frames(rig, simulator_with(rig, {p}),
                  std::vector<cv::Point2d>(size_t(std::max(1, exposures)), cv::Point2d(0, 0)), 1u << 24, stage_z_um);
  return track::teach_target(spec.name, frames, rig.views, part_region_um(spec, {0, 0}, 0),
                             {spec.length_um, spec.width_um});
}

// The gripper's model: the last 700 um of both jaws, with a thin band of
// plate along their edges (the edges locate it) but not the gap between
// them; taught from renders of the gripper alone. The gripper hangs from the
// cameras' side while the plate moves under it, so the model is the mean of
// nine renders with the plate moved by up to 400 um: the plate's texture in
// the edge bands averages out and no longer decides the score (taught at
// one plate position, the mid zoom's score fell from 98 to 62 once the plate
// had moved 370 um).
track::TargetModel teach_gripper(const ExperimentRig& rig, const sim::Gripper& g) {
  std::vector<cv::Point2d> plate_um;
  for (const double sx : {-400.0, 0.0, 400.0})
    for (const double sy : {-400.0, 0.0, 400.0}) plate_um.emplace_back(sx, sy);
  const std::vector<cv::Mat> frames = mean_frames(rig, simulator_with(rig, {}, g), plate_um, 1u << 25);
  const double a = g.angle_deg * CV_PI / 180, back_um = 700, band_um = 60;
  const cv::Point2d dir(std::cos(a), -std::sin(a));  // along the jaws, towards the tips
  const cv::Point2d tip(g.x_um, g.y_um), c = tip - dir * ((back_um - band_um) / 2);
  const double length = back_um + band_um, span = g.opening_um + 2 * (g.tip_width_um + band_um);
  const cv::RotatedRect region(cv::Point2f(float(c.x), float(c.y)), cv::Size2f(float(length), float(span)),
                               float(-g.angle_deg));
  const cv::RotatedRect gap(cv::Point2f(float(c.x), float(c.y)),
                            cv::Size2f(float(length + 2), float(g.opening_um - 2 * band_um)), float(-g.angle_deg));
  track::TargetModel m = track::teach_target("gripper", frames, rig.views, region, {length, span}, 12, {gap});
  // The gripper's point is the midpoint between its tips, not the model's centre.
  for (size_t v = 0; v < rig.views.size(); ++v)
    m.center_offset_px[v] += rig.views[v].to_px(tip) - rig.views[v].to_px(c);
  return m;
}

std::vector<track::TargetModel> teach_jaws(const ExperimentRig& rig, const sim::Gripper& g) {
  std::vector<cv::Point2d> plate_um;  // the plate averaged out of the bands, as for teach_gripper
  for (const double sx : {-400.0, 0.0, 400.0})
    for (const double sy : {-400.0, 0.0, 400.0}) plate_um.emplace_back(sx, sy);
  const std::vector<cv::Mat> frames = mean_frames(rig, simulator_with(rig, {}, g), plate_um, 1u << 26);
  // The tip's end is what places a jaw along its length (its sides only across it), so the model reaches
  // further past the tip than it does along the jaw's sides. It stops at the jaw's inner face: between the
  // jaws lies what they grip (and, on the way there, parts they pass over), not plate.
  const double back_um = 400, band_um = 60, front_um = 150;
  const double span = g.tip_width_um + (g.jaw_width_um - g.tip_width_um) * back_um / g.jaw_length_um + band_um;
  const cv::Matx23d world = sim::world_from_local({g.x_um, g.y_um}, g.angle_deg);
  std::vector<track::TargetModel> jaws;
  for (const double side : {1.0, -1.0}) {
    // In the gripper's frame: the jaw runs back from x = 0, its inner face at y = side * opening / 2.
    const cv::Point2d corner_local(0, side * g.opening_um / 2);
    const cv::Point2d centre_local((front_um - back_um) / 2, side * (g.opening_um / 2 + span / 2));
    const cv::Point2d corner = sim::apply(world, corner_local), c = sim::apply(world, centre_local);
    const cv::RotatedRect region(cv::Point2f(float(c.x), float(c.y)),
                                 cv::Size2f(float(back_um + front_um), float(span)), float(-g.angle_deg));
    track::TargetModel m =
        track::teach_target(side > 0 ? "jaw+y" : "jaw-y", frames, rig.views, region, {back_um + front_um, span}, 12);
    for (size_t v = 0; v < rig.views.size(); ++v)
      m.center_offset_px[v] += rig.views[v].to_px(corner) - rig.views[v].to_px(c);
    // A third of the model is plate, whose texture where the jaw is turned to (not averaged out there) costs
    // the low zoom's small jaw up to 20 points. The other jaw, the hints and the gripper's shape keep a jaw
    // from taking something else (the parts' minimum of 75 is what tells alike parts apart).
    m.min_score = 65;
    jaws.push_back(std::move(m));
  }
  return jaws;
}

}  // namespace multiscope::experiments
