#include "focus_runs.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "multiscope/common/error.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/stage/simulated_stage.h"

namespace multiscope::experiments {

namespace {

// The IC of the experiment: marking seed 7, at plate (150, -80), turned 25 degrees.
sim::PlacedPart the_ic() { return ic_part(7, {150, -80}, 25); }

// Where `surface` of the scene's object `object` is in focus in view v, on
// the stage's z scale (the truth: its world z, with the stage's z at 0, less
// the focal plane's); the plate's for object -1.
double in_focus_z_um(const sim::MicroscopeSimulator& s, int object, const std::string& surface, size_t v) {
  const sim::FrameTruth t = s.truth({0, 0});
  if (object < 0) return t.plate_z_um - t.focus_z_um.at(v);
  for (const sim::SurfaceTruth& f : t.objects.at(size_t(object)).surfaces)
    if (f.name == surface) return f.z_um - t.focus_z_um.at(v);
  return NAN;
}

// A stage, the rig's cameras rendering where it is, and the io of a focus search.
struct World {
  stage::SimulatedStage stage;
  camera::CameraSet cameras;
  focus::FocusIO io;
  World(const ExperimentRig& rig, const sim::MicroscopeSimulator& s, const stage::StageTravel& travel, double z_um,
        uint64_t first_frame)
      : stage(travel, {}, {0, 0, z_um}),
        cameras(sim_cameras(
            rig, s, [this] { return stage.position(); }, first_frame)) {
    io.cameras = &cameras;
    io.stage = &stage;
    io.wait = [this](double dt) { stage.advance(dt); };
  }
};

// The target's region in every view, from the tracker's pose on the next
// capture (frames: that capture); InputError when the tracker does not find it.
std::vector<std::optional<focus::Region>> tracked_regions(World& w, const ExperimentRig& rig,
                                                          const track::TargetModel& model, int& frames) {
  track::MultiViewTracker tracker(rig.views);
  tracker.add_target(model);
  for (int i = 0; i < 5; ++i) {
    const track::TrackFrame f = tracker.update(w.cameras.capture().filtered, i / 30.0);
    ++frames;
    const track::TargetState& s = f.targets[0];
    if (s.tracked) return focus::target_regions(rig.views, s.um, s.angle_deg, s.size_um);
  }
  throw InputError("experiment focus: the tracker does not find the IC");
}

FocusRunResult autofocus_once(const ExperimentRig& rig, const sim::MicroscopeSimulator& s,
                              const track::TargetModel& model, const stage::StageTravel& travel, double start_z_um,
                              double truth_z_um, const FocusExperimentOptions& o, uint64_t first_frame) {
  World w(rig, s, travel, start_z_um, first_frame);
  FocusRunResult r;
  r.start_z_um = start_z_um;
  const auto regions = tracked_regions(w, rig, model, r.frames);
  const focus::AutofocusResult a = focus::autofocus(w.io, regions, o.autofocus);
  r.succeeded = a.succeeded;
  r.reason = a.reason;
  r.z_um = a.z_um;
  r.error_um = a.z_um - truth_z_um;
  r.frames += a.frames;
  r.time_s = a.time_s;
  return r;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

void autofocus_runs(const ExperimentRig& rig, const sim::MicroscopeSimulator& s, const track::TargetModel& model,
                    const stage::StageTravel& travel, const FocusExperimentOptions& o, FocusExperimentResult& r) {
  std::mt19937_64 rng(rig.seed * 7919 + 14);
  std::uniform_real_distribution<double> start(r.truth_z_um - o.start_range_um, r.truth_z_um + o.start_range_um);
  std::vector<double> frames, times, errors;
  for (int i = 0; i < o.runs; ++i) {
    const FocusRunResult run =
        autofocus_once(rig, s, model, travel, start(rng), r.truth_z_um, o, (3u << 24) + 4096u * i);
    r.runs.push_back(run);
    if (run.succeeded) {
      ++r.succeeded;
      errors.push_back(std::abs(run.error_um));
      r.max_error_um = std::max(r.max_error_um, std::abs(run.error_um));
    }
    frames.push_back(run.frames);
    times.push_back(run.time_s);
    r.max_frames = std::max(r.max_frames, double(run.frames));
    r.max_time_s = std::max(r.max_time_s, run.time_s);
    if (o.progress) o.progress(i + 1, o.runs + 2);
  }
  r.median_error_um = median(errors);
  r.median_frames = median(frames);
  r.median_time_s = median(times);
}

// The sweep, the high zoom's depth map and the heights of the IC's top and of the plate.
void sweep(const ExperimentRig& rig, const sim::MicroscopeSimulator& s, const track::TargetModel& model,
           const stage::StageTravel& travel, const FocusExperimentOptions& o, FocusExperimentResult& r) {
  for (double z = o.sweep_from_um; z <= o.sweep_to_um + 1e-9; z += o.sweep_step_um) r.sweep_z_um.push_back(z);
  World w(rig, s, travel, o.sweep_from_um, 5u << 24);
  int frames = 0;
  const auto regions = tracked_regions(w, rig, model, frames);
  const std::vector<focus::FocusStack> stacks =
      focus::sweep_stacks(w.io, r.sweep_z_um, o.autofocus.move, &r.sweep_time_s);
  const size_t high = stacks.size() - 1;
  r.map = focus::depth_from_focus(stacks[high], o.depth);
  const cv::Mat& h = r.map.height_um;
  r.valid_fraction = double(cv::countNonZero(h == h)) / double(h.total());
  // The single frame: the sweep's nearest the plate's focus, the rig's home
  // (what the high zoom sees there: the IC's top 300 um out of focus).
  const double plate_z = in_focus_z_um(s, -1, "", high);
  size_t k = 0;
  for (size_t i = 0; i < stacks[high].z_um.size(); ++i)
    if (std::abs(stacks[high].z_um[i] - plate_z) < std::abs(stacks[high].z_um[k] - plate_z)) k = i;
  r.single_frame = stacks[high].frames[k];
  r.single_frame_z_um = stacks[high].z_um[k];
  // The top: the tracked region. The plate: the view outside the part's
  // outline grown by 150 um (its blur reaches out, its leads stick out).
  const sim::PartSpec spec = the_ic().spec;
  const focus::Region& top = *regions[high];
  const sim::PlacedPart p = the_ic();
  const auto part =
      focus::target_regions({rig.views[high]}, {p.x_um, p.y_um}, p.angle_deg,
                            {spec.length_um + 300, spec.width_um + 2 * spec.lead_length_um + 300}, 1.0)[0];
  focus::Region plate;
  cv::bitwise_not(part ? part->mask : cv::Mat::zeros(h.size(), CV_8U), plate.mask);
  const std::string view = rig.views[high].name;
  auto height = [&](const char* surface, const focus::Region& region, double truth) {
    FocusHeight f{surface, view, focus::surface_height_um(stacks[high], region), truth, 0, 0};
    f.error_um = f.measured_um - truth;
    f.map_median_um = focus::median_height_um(r.map, region.mask);
    r.heights.push_back(f);
  };
  height("IC top", top, r.truth_z_um);
  height("plate", plate, plate_z);
}

// Table 2 at z = 0 and with the stage at the parts' focus, found by
// autofocus on the first part from the rig's home, within the rig's own travel.
void table2_in_focus(const ExperimentRig& rig, const track::TargetModel& model, const FocusExperimentOptions& o,
                     FocusExperimentResult& r) {
  Table2Options t;
  r.table2_at_zero = run_table2(rig, t);
  const std::vector<sim::PlacedPart> parts = {ic_part(7, {t.part_a.x, t.part_a.y}, t.part_a.z),
                                              ic_part(7, {t.part_b.x, t.part_b.y}, t.part_b.z)};
  World w(rig, simulator_with(rig, parts), rig.rig.stage, 0.0, 6u << 24);
  track::MultiViewTracker tracker(rig.views);
  tracker.add_target_near(model, {t.part_a.x, t.part_a.y}, 300);
  const track::TrackFrame f = tracker.update(w.cameras.capture().filtered, 0);
  if (!f.targets[0].tracked) throw InputError("experiment focus: the tracker does not find Table 2's first part");
  const track::TargetState& st = f.targets[0];
  const focus::AutofocusResult a =
      focus::autofocus(w.io, focus::target_regions(rig.views, st.um, st.angle_deg, st.size_um), o.autofocus);
  if (!a.succeeded) throw InputError("experiment focus: cannot focus Table 2's parts: " + a.reason);
  r.table2_z_um = a.z_um;
  t.stage_z_um = a.z_um;
  r.table2_in_focus = run_table2(rig, t);
  r.table2_run = true;
}

void check(const FocusExperimentOptions& o) {
  if (o.runs < 1) throw InputError("experiment focus: --runs must be at least 1");
  if (!(o.start_range_um > 0) || !(o.below_plate_um >= 0) || !(o.sweep_step_um > 0) ||
      !(o.sweep_to_um > o.sweep_from_um + 2 * o.sweep_step_um))
    throw InputError(
        "experiment focus: the start range, the sweep and its step must be positive, three steps at least");
}

}  // namespace

FocusExperimentResult run_focus(const ExperimentRig& rig, const FocusExperimentOptions& o) {
  check(o);
  FocusExperimentResult r;
  r.rig = rig.rig.name;
  const sim::MicroscopeSimulator s = simulator_with(rig, {the_ic()});
  const size_t high = rig.views.size() - 1;
  r.truth_z_um = in_focus_z_um(s, 0, "top", high);
  stage::StageTravel travel = rig.rig.stage;
  travel.z_min_um = std::min(travel.z_min_um, -o.below_plate_um);
  const track::TargetModel model = teach_part(rig, the_ic().spec);
  autofocus_runs(rig, s, model, travel, o, r);
  sweep(rig, s, model, travel, o, r);
  if (o.progress) o.progress(o.runs + 1, o.runs + 2);
  if (o.table2) table2_in_focus(rig, model, o, r);
  if (o.progress) o.progress(o.runs + 2, o.runs + 2);
  return r;
}

}  // namespace multiscope::experiments
