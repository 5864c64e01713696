#include "demo.h"

#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "demo_part.h"
#include "multiscope/common/error.h"
#include "multiscope/control/selective_fov.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/stage/simulated_stage.h"
#include "multiscope/track/teach.h"

namespace multiscope::experiments {

namespace {
cv::Point2d truth_px(const sim::ObjectTruth& o, size_t v) { return o.views[v].center_px; }

// The servo's result, and its residual by the simulator's truth.
ServoRun servo_run(const control::ServoResult& sr, const DemoOptions& o, const ExperimentRig& rig,
                   const sim::MicroscopeSimulator& scene, stage::StagePosition s, uint64_t frame, int high) {
  ServoRun run;
  run.start_um = {o.target.x, o.target.y};
  run.angle_deg = o.target.z;
  run.succeeded = sr.succeeded;
  run.reason = sr.reason;
  run.time_s = sr.time_s;
  run.frames = sr.frames;
  run.residual_px = sr.residual_px;
  run.residual_um = sr.residual_um;
  run.path_um = sr.path_um;
  const sim::FrameTruth truth = scene.truth({s.x_um, s.y_um}, frame);
  const geometry::ViewGeometry& g = rig.true_views[size_t(high)];
  const cv::Point2d centre((g.size_px.width - 1) / 2.0, (g.size_px.height - 1) / 2.0);
  run.true_residual_px = cv::norm(truth_px(truth.objects[0], size_t(high)) - centre);
  run.true_residual_um = run.true_residual_px * g.um_per_px();
  return run;
}

// One sweep frame against the truth. Tracker order IC, IC-2, gripper; truth
// order parts, then the gripper.
void score_frame(DemoResult& r, const track::TrackFrame& f, const sim::FrameTruth& truth) {
  for (size_t k = 0; k < 3 && k < f.targets.size(); ++k) {
    const track::TargetState& ts = f.targets[k];
    DemoTargetSummary& sum = r.targets[k];
    ++sum.frames;
    if (!ts.tracked) continue;
    ++sum.tracked_frames;
    sum.max_error_um = std::max(sum.max_error_um, cv::norm(ts.um - truth.objects[k].world_um));
    for (size_t v = 0; v < ts.views.size(); ++v) sum.view_frames[v] += ts.views[v].found ? 1 : 0;
  }
  if (f.targets[0].tracked && f.targets[1].tracked && !f.distances.empty())
    r.max_distance_error_um =
        std::max(r.max_distance_error_um,
                 std::abs(f.distances[0].um - cv::norm(truth.objects[0].world_um - truth.objects[1].world_um)));
}

// The sweep along x about the centred position: as wide as asked, but within
// the travel on both sides of it.
control::SineTrajectory sweep_about(stage::StagePosition centred, const stage::StageTravel& tr, const DemoOptions& o) {
  control::SineTrajectory sine;
  sine.amplitude_um =
      std::max(0.0, std::min({o.sweep_amplitude_um, tr.x_max_um - centred.x_um - 1, centred.x_um - tr.x_min_um - 1}));
  sine.period_s = o.sweep_period_s;
  sine.offset_um = {centred.x_um, centred.y_um};
  return sine;
}

// Moves the stage to the sweep's next point, fast enough to be there in dt.
void step_stage(stage::SimulatedStage& st, const stage::StageTravel& travel, cv::Point2d next, double dt) {
  const stage::StagePosition s = st.position();
  stage::MoveRequest mr;
  mr.target = {next.x, next.y, s.z_um};
  mr.speed_um_s = std::min(travel.max_speed_um_s, cv::norm(next - cv::Point2d(s.x_um, s.y_um)) / dt * 1.05 + 1);
  const std::string why = stage::refusal_reason(travel, mr);
  if (!why.empty()) throw InputError("demo: the sweep leaves the stage's travel: " + why);
  st.move_to(mr);
  st.advance(dt);
}

// The demo's world: its models, the scene of two ICs and the gripper, the
// stage and the cameras rendering where it is.
struct DemoWorld {
  track::TargetModel ic, ic2, grip;
  sim::Gripper gripper;
  sim::MicroscopeSimulator scene;
  stage::SimulatedStage st;
  camera::CameraSet cams;
  const DemoOptions& o;
  uint64_t frame = 0;  // the last capture's

  DemoWorld(const ExperimentRig& rig, const DemoOptions& options)
      : gripper(gripper_at(options.gripper)),
        scene(demo_scene(rig, options, gripper)),
        st(rig.rig.stage),
        cams(sim_cameras(rig, scene, [this] { return st.position(); })),
        o(options) {
    ic = o.part_model ? *o.part_model : teach_part(rig, demo_part_spec());
    ic.name = demo_part_spec().name;
    ic2 = ic;
    ic2.name = "IC-2";
    grip = teach_gripper(rig, gripper);
  }
  camera::CameraCapture capture() {
    camera::CameraCapture c = cams.capture();
    frame = c.raw[0].sequence;
    if (o.on_capture) o.on_capture(c);
    return c;
  }
  static sim::Gripper gripper_at(cv::Point3d pose) {
    sim::Gripper g;
    g.x_um = pose.x, g.y_um = pose.y, g.angle_deg = pose.z;
    return g;
  }
  static sim::MicroscopeSimulator demo_scene(const ExperimentRig& rig, const DemoOptions& o, const sim::Gripper& g) {
    std::vector<sim::PlacedPart> parts(2);
    parts[0].spec = parts[1].spec = demo_part_spec();
    parts[0].x_um = o.target.x, parts[0].y_um = o.target.y, parts[0].angle_deg = o.target.z;
    parts[1].x_um = o.other.x, parts[1].y_um = o.other.y, parts[1].angle_deg = o.other.z;
    return simulator_with(rig, parts, g);
  }
};

// 1. Selective field of view on "IC". The operator points at the part in
// the low zoom (a click a few pixels off its centre): of the two identical
// ICs, this one is to be centred.
ServoRun centre(DemoWorld& w, const ExperimentRig& rig, track::MultiViewTracker& tracker, int& target) {
  control::ServoIO io;
  io.stage = &w.st;
  io.capture = [&] { return w.capture().filtered; };
  io.wait = [&](double dt) { w.st.advance(dt); };
  const int high = rig.rig.reference_camera();
  const sim::FrameTruth before = w.scene.truth({0, 0}, 0);
  const cv::Point2d click_px = before.objects[0].views[0].center_px + cv::Point2d(3, -2);
  target = tracker.add_target_near(w.ic, rig.views[0].to_um(click_px), 0.5 * demo_part_spec().length_um);
  const control::ServoResult sr = control::center_target(tracker, target, high, io, w.o.servo);
  return servo_run(sr, w.o, rig, w.scene, w.st.position(), w.frame, high);
}

// The target's match score in the high zoom on the next frame (0: not found there).
double high_score(DemoWorld& w, track::MultiViewTracker& tracker, int target, int high, double t_s,
                  track::TargetState* state = nullptr) {
  const track::TrackFrame f = tracker.update(w.capture().filtered, t_s);
  const track::TargetState& s = f.targets.at(size_t(target));
  if (state) *state = s;
  const track::ViewObservation& ob = s.views.at(size_t(high));
  return s.tracked && ob.found ? ob.score : 0.0;
}

// 2. Autofocus on the centred part's top, over its body where the tracker
// sees it; its high-zoom score before and after.
DemoFocus focus_part(DemoWorld& w, const ExperimentRig& rig, track::MultiViewTracker& tracker, int target, double t_s) {
  const int high = rig.rig.reference_camera();
  DemoFocus d;
  d.run = true;
  track::TargetState s;
  d.high_score_before = high_score(w, tracker, target, high, t_s, &s);
  d.start_z_um = d.z_um = w.st.position().z_um;
  if (!s.tracked) {
    d.reason = "the tracker lost the part";
    return d;
  }
  focus::FocusIO io;
  io.capture = [&] { return w.capture(); };
  for (const auto& g : rig.views) io.names.push_back(g.name);
  io.stage = &w.st;
  io.wait = [&](double dt) { w.st.advance(dt); };
  const focus::AutofocusResult a =
      focus::autofocus(io, focus::target_regions(rig.views, s.um, s.angle_deg, s.size_um), w.o.autofocus);
  d.succeeded = a.succeeded;
  d.reason = a.reason;
  d.z_um = a.z_um;
  d.frames = a.frames;
  d.time_s = a.time_s;
  // The truth: the part's top is in focus in the high zoom with the stage's z at its height less the focal plane's.
  const sim::FrameTruth t = w.scene.truth({0, 0});
  for (const sim::SurfaceTruth& f : t.objects.at(0).surfaces)
    if (f.name == "top") d.error_um = a.z_um - (f.z_um - t.focus_z_um.at(size_t(high)));
  d.high_score_after = high_score(w, tracker, target, high, t_s + a.time_s);
  return d;
}

// 3. The other IC and the gripper join; the stage sweeps along x about
// where the part was centred, so the part leaves the high zoom and returns.
void sweep(DemoWorld& w, const ExperimentRig& rig, track::MultiViewTracker& tracker, double t0, DemoResult& r) {
  const DemoOptions& o = w.o;
  const size_t nv = rig.views.size();
  const int high = rig.rig.reference_camera();
  tracker.add_target(w.ic2);
  tracker.add_target(w.grip);
  const std::vector<track::TargetModel> models = {w.ic, w.ic2, w.grip};
  const control::SineTrajectory sine = sweep_about(w.st.position(), rig.rig.stage, o);
  const double dt = 1.0 / o.frame_rate_hz;
  const int total = int(std::lround(o.sweep_cycles * o.sweep_period_s * o.frame_rate_hz));
  r.targets.resize(3);
  for (size_t k = 0; k < 3; ++k) r.targets[k].name = models[k].name, r.targets[k].view_frames.assign(nv, 0);
  bool was_in_high = true, out_shot = false;
  double wall_ms = 0;
  for (int i = 0; i <= total; ++i) {
    const double t = i * dt;
    const auto w0 = std::chrono::steady_clock::now();
    const stage::StagePosition s = w.st.position();
    const camera::CameraCapture c = w.capture();
    const std::vector<cv::Mat>& views = c.filtered;
    const track::TrackFrame f = tracker.update(views, t0 + t);
    wall_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    const sim::FrameTruth truth = w.scene.truth({s.x_um, s.y_um}, w.frame);
    score_frame(r, f, truth);
    const bool in_high = f.targets[0].views[size_t(high)].found;
    if (in_high && !was_in_high) ++r.targets[0].handoffs;
    if (!in_high && !out_shot && o.on_snapshot) o.on_snapshot("out-of-high-zoom", views, f), out_shot = true;
    was_in_high = in_high;
    if (i == 0 && o.on_snapshot) o.on_snapshot("centred", views, f);
    if (i == total && o.on_snapshot) o.on_snapshot("end", views, f);
    if (o.on_frame) o.on_frame(f, truth);
    if (i == total) break;
    step_stage(w.st, rig.rig.stage, sine.at(t + dt), dt);
  }
  r.frames = total + 1;
  r.sim_time_s = total * dt;
  r.mean_frame_ms = wall_ms / r.frames;
}
}  // namespace

sim::PartSpec demo_part_spec() { return ic_part(7, {0, 0}, 0).spec; }

DemoResult run_demo(const ExperimentRig& rig, const DemoOptions& o) {
  if (o.sweep_cycles < 0 || !(o.sweep_period_s > 0) || !(o.frame_rate_hz > 0) || !(o.sweep_amplitude_um >= 0))
    throw InputError("demo: sweep cycles, period, amplitude and frame rate must be positive");
  DemoWorld w(rig, o);
  track::MultiViewTracker tracker(rig.views);
  int target = 0;
  DemoResult r;
  r.servo = centre(w, rig, tracker, target);
  if (!r.servo.succeeded) return r;
  double t0 = r.servo.time_s;
  if (o.focus) {
    r.focus = focus_part(w, rig, tracker, target, t0);
    t0 += r.focus.time_s + 2 / o.frame_rate_hz;  // and the frames before and after
  }
  sweep(w, rig, tracker, t0, r);
  return r;
}

std::vector<cv::Mat> annotate_views(const std::vector<cv::Mat>& views,
                                    const std::vector<geometry::ViewGeometry>& geometry, const track::TrackFrame& frame,
                                    const std::vector<track::TargetModel>& models) {
  std::vector<cv::Mat> out;
  const size_t high = geometry.size() - 1;
  for (size_t v = 0; v < views.size(); ++v) {
    cv::Mat c;
    cv::cvtColor(views[v], c, cv::COLOR_GRAY2BGR);
    const geometry::ViewGeometry& g = geometry[v];
    if (v != high) {  // the high zoom's field
      const geometry::ViewGeometry& h = geometry[high];
      std::vector<cv::Point> poly;
      for (const cv::Point2d corner :
           {cv::Point2d(-0.5, -0.5), cv::Point2d(h.size_px.width - 0.5, -0.5),
            cv::Point2d(h.size_px.width - 0.5, h.size_px.height - 0.5), cv::Point2d(-0.5, h.size_px.height - 0.5)}) {
        const cv::Point2d p = g.to_px(h.to_um(corner));
        poly.emplace_back(int(std::lround(p.x)), int(std::lround(p.y)));
      }
      cv::polylines(c, poly, true, cv::Scalar(200, 160, 0), 1, cv::LINE_AA);
    }
    for (size_t k = 0; k < frame.targets.size(); ++k) {
      const track::TargetState& s = frame.targets[k];
      if (!s.tracked || v >= s.views.size()) continue;
      const track::ViewObservation& ob = s.views[v];
      const cv::Point2d at = ob.found ? ob.px : s.px[v];
      const double angle = ob.found ? ob.angle_deg : g.angle_to_view_deg(s.angle_deg);
      const cv::Size2d size_um = k < models.size() ? models[k].size_um : s.size_um;
      const cv::RotatedRect box(cv::Point2f(float(at.x), float(at.y)),
                                cv::Size2f(float(size_um.width / g.um_per_px()), float(size_um.height / g.um_per_px())),
                                float(-angle));
      cv::Point2f pts[4];
      box.points(pts);
      const cv::Scalar colour = ob.found ? cv::Scalar(40, 200, 40) : cv::Scalar(60, 60, 220);
      for (int i = 0; i < 4; ++i) cv::line(c, pts[i], pts[(i + 1) % 4], colour, 1, cv::LINE_AA);
      char label[64];
      std::snprintf(label, sizeof label, "%s %.0f", s.name.c_str(), ob.found ? ob.score : 0.0);
      cv::putText(c, label, cv::Point(int(at.x) + 4, int(at.y) - 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, colour, 1,
                  cv::LINE_AA);
    }
    // A scale bar: 500 um.
    const double bar_px = 500 / g.um_per_px();
    const cv::Point p0(12, c.rows - 14), p1(12 + int(std::lround(bar_px)), c.rows - 14);
    cv::line(c, p0, p1, cv::Scalar(255, 255, 255), 2);
    cv::putText(c, "500 um", cv::Point(p0.x, p0.y - 6), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
    cv::putText(c, g.name, cv::Point(8, 16), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    out.push_back(c);
  }
  return out;
}

}  // namespace multiscope::experiments
