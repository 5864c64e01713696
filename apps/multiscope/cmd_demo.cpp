// multiscope demo: the main job on the built-in simulator. The part "IC" is
// found in the low zoom and centred in the high zoom (selective field of
// view), and its top focused in the high zoom (autofocus on the stage's z:
// the high-zoom scores before and after are printed); then the stage sweeps while both ICs and the gripper are tracked
// in every view. Prints the steps and per-second tracking lines, writes the annotated views, plots and a JSON log into
// --out.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "commands.h"
#include "experiments/demo.h"
#include "experiments/demo_part.h"
#include "experiments/results_json.h"
#include "gnuplot.h"
#include "multiscope/common/error.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/record/recorder.h"
#include "multiscope/rig/rig_cameras.h"
#include "output_dir.h"

namespace multiscope::cli {

namespace {
namespace ex = multiscope::experiments;

struct DemoArgs {
  std::string rig = "realistic", calibrate = "auto", out = "out/demo", db, record;
  uint64_t seed = 1;
  int cycles = 3;
  bool json = false;
};

std::string target_line(const track::TargetState& s, size_t nv) {
  char b[256];
  if (!s.tracked) {
    std::snprintf(b, sizeof b, "%-8s lost", s.name.c_str());
    return b;
  }
  std::string scores;
  for (size_t v = 0; v < nv; ++v) {
    char sc[16];
    std::snprintf(sc, sizeof sc, "%s%s", v ? "/" : "",
                  s.views[v].found ? std::to_string(int(std::lround(s.views[v].score))).c_str() : "-");
    scores += sc;
  }
  std::snprintf(b, sizeof b, "%-8s (%8.1f, %8.1f) um %7.1f deg  scores %-10s", s.name.c_str(), s.um.x, s.um.y,
                s.angle_deg, scores.c_str());
  return b;
}

void print_rig(const ex::ExperimentRig& rig) {
  std::printf("multiscope demo on the %s rig (simulated cameras", rig.rig.name.c_str());
  if (rig.calibrated) std::printf(", geometry calibrated from stage moves in %.1f s", rig.calibration_s);
  std::printf(")\n");
  for (const auto& g : rig.views) std::printf("  %-5s x%.1f  %.4f um/px\n", g.name.c_str(), g.zoom, g.um_per_px());
}

// --record: the rig as the vision uses it (calibrated geometry when measured).
std::unique_ptr<record::Recorder> open_recorder(const ex::ExperimentRig& rig, const std::string& dir) {
  rig::RigConfig recorded = rig.rig;
  for (size_t v = 0; v < recorded.cameras.size(); ++v) {
    recorded.cameras[v].geometry = rig.views[v];
    recorded.cameras[v].calibrated = recorded.cameras[v].calibrated || rig.calibrated;
  }
  return std::make_unique<record::Recorder>(rig::recording_options(recorded, dir));
}

// The part comes from the parts database; a fresh set-up teaches it there
// first (through the geometry the vision uses: calibrated when measured).
track::TargetModel demo_part_model(const ex::ExperimentRig& rig, const std::string& db_path, bool text) {
  db::PartsDb parts = db::PartsDb::open(db_path);
  rig::RigConfig taught_rig = rig.rig;
  for (size_t v = 0; v < taught_rig.cameras.size(); ++v) taught_rig.cameras[v].geometry = rig.views[v];
  sim::PlacedPart alone;
  alone.spec = ex::demo_part_spec();
  const sim::MicroscopeSimulator teach_sim = ex::simulator_with(rig, {alone});
  const bool added = ex::ensure_demo_part(parts, taught_rig, teach_sim);
  if (text)
    std::printf("  part %s %s the parts database %s\n", ex::kDemoPartName, added ? "taught into" : "taken from",
                db_path.c_str());
  return db::to_target_model(parts.get(ex::kDemoPartName), rig.views);
}

nlohmann::json frame_json(const track::TrackFrame& f, const sim::FrameTruth& truth) {
  nlohmann::json targets = nlohmann::json::array();
  for (const auto& s : f.targets) {
    nlohmann::json views = nlohmann::json::array();
    for (const auto& ob : s.views)
      views.push_back(
          {{"found", ob.found}, {"px", {ob.px.x, ob.px.y}}, {"angle_deg", ob.angle_deg}, {"score", ob.score}});
    targets.push_back({{"name", s.name},
                       {"tracked", s.tracked},
                       {"um", {s.um.x, s.um.y}},
                       {"angle_deg", s.angle_deg},
                       {"size_um", {s.size_um.width, s.size_um.height}},
                       {"views", views}});
  }
  nlohmann::json d = nlohmann::json::array();
  for (const auto& x : f.distances) d.push_back({{"a", x.a}, {"b", x.b}, {"um", x.um}, {"px", x.px}});
  return {{"t_s", f.t_s}, {"stage_um", {truth.stage_um.x, truth.stage_um.y}}, {"targets", targets}, {"distances", d}};
}

// What the run keeps per frame: the JSON log, the plot's series, the
// per-second text lines.
struct DemoLog {
  nlohmann::json frames = nlohmann::json::array();
  std::vector<std::array<double, 4>> series;  // t, IC x, IC-2 x, gripper x
  int last_second = -1;
  double start_s = 0;
  bool header = false;

  void add(const track::TrackFrame& f, const sim::FrameTruth& truth, bool text, double amplitude_um) {
    series.push_back({f.t_s, f.targets[0].um.x, f.targets[1].um.x, f.targets[2].um.x});
    frames.push_back(frame_json(f, truth));
    if (!text) return;
    if (!header) {
      std::printf(
          "3. tracking IC, IC-2 and the gripper in every view while the stage sweeps x by +-%.0f um "
          "(scores per view low/mid/high; - = not in that view)\n",
          amplitude_um);
      header = true;
    }
    if (frames.size() == 1) start_s = f.t_s;
    const int second = int(std::floor(f.t_s - start_s + 1e-9));
    if (second == last_second) return;
    last_second = second;
    const size_t nv = f.targets[0].views.size();
    std::printf("  t %6.2f s stage (%7.1f, %7.1f) | %s | %s | %s | IC to IC-2 %.1f um\n", f.t_s, truth.stage_um.x,
                truth.stage_um.y, target_line(f.targets[0], nv).c_str(), target_line(f.targets[1], nv).c_str(),
                target_line(f.targets[2], nv).c_str(), f.distances.empty() ? NAN : f.distances[0].um);
    std::fflush(stdout);
  }
};

void write_plot(const std::filesystem::path& out, const std::string& rig_name, const ex::DemoResult& r,
                const std::vector<std::array<double, 4>>& series) {
  std::ostringstream s;
  s << gnuplot_png_terminal(900, 420) << "set output " << gnuplot_quote((out / "demo.png").string()) << "\n"
    << "set multiplot layout 1,2 title " << gnuplot_quote("multiscope demo (" + rig_name + " rig)") << " noenhanced\n"
    << "set grid\nset title 'selective field of view: stage path'\nset xlabel 'stage x (um)'\nset ylabel 'stage y "
       "(um)'\n"
    << "unset key\nset yrange [*:*] reverse\n$p << EOD\n";
  for (const auto& q : r.servo.path_um) s << q.x << " " << q.y << "\n";
  s << "EOD\nplot $p using 1:2 with linespoints pt 7 ps 0.3\nset yrange [*:*] noreverse\n"
    << "set title 'tracking: world x of each target'\nset xlabel 'time (s)'\nset ylabel 'x (um)'\nset key bottom "
       "right\n$t << EOD\n";
  for (const auto& x : series) s << x[0] << " " << x[1] << " " << x[2] << " " << x[3] << "\n";
  s << "EOD\nplot $t using 1:2 with lines title 'IC', '' using 1:3 with lines title 'IC-2', '' using 1:4 with lines "
       "title 'gripper'\n"
    << "unset multiplot\n";
  run_gnuplot(s.str(), "demo plot");
}

nlohmann::json result_json(const ex::ExperimentRig& rig, const ex::DemoResult& r) {
  nlohmann::json targets = nlohmann::json::array();
  for (const auto& t : r.targets)
    targets.push_back({{"name", t.name},
                       {"frames", t.frames},
                       {"tracked_frames", t.tracked_frames},
                       {"max_error_um", t.max_error_um},
                       {"view_frames", t.view_frames},
                       {"handoffs", t.handoffs}});
  const ex::DemoFocus& f = r.focus;
  nlohmann::json focus = nullptr;
  if (f.run)
    focus = {{"succeeded", f.succeeded},
             {"reason", f.reason},
             {"start_z_um", f.start_z_um},
             {"z_um", f.z_um},
             {"error_um", f.error_um},
             {"frames", f.frames},
             {"time_s", f.time_s},
             {"high_score_before", f.high_score_before},
             {"high_score_after", f.high_score_after}};
  return {{"rig", ex::rig_json(rig)},
          {"part", "IC"},
          {"servo", ex::to_json(r.servo)},
          {"focus", focus},
          {"tracking",
           {{"frames", r.frames},
            {"sim_time_s", r.sim_time_s},
            {"mean_frame_ms", r.mean_frame_ms},
            {"max_distance_error_um", r.max_distance_error_um},
            {"targets", targets}}}};
}

void print_summary(const ex::DemoResult& r, const nlohmann::json& j) {
  const auto& s = r.servo;
  std::printf(
      "%s IC %s in %.2f s of stage time (%d frames): residual %.3f px / %.3f um in the high zoom "
      "(truth %.3f px)\n",
      s.succeeded ? "  " : "  FAILED:", s.succeeded ? "centred" : s.reason.c_str(), s.time_s, s.frames, s.residual_px,
      s.residual_um, s.true_residual_px);
  const ex::DemoFocus& f = r.focus;
  if (f.run && f.succeeded)
    std::printf(
        "  IC's top in focus at z %.1f um (%+.2f um from the truth) in %.2f s of stage time (%d frames): "
        "high-zoom score %.0f before, %.0f after\n",
        f.z_um, f.error_um, f.time_s, f.frames, f.high_score_before, f.high_score_after);
  else if (f.run)
    std::printf("  IC not focused (%s): high-zoom score %.0f\n", f.reason.c_str(), f.high_score_before);
  if (s.succeeded) {
    std::printf("4. summary: %d frames (%.1f s), %.2f ms per frame triple (render + filters + tracking)\n", r.frames,
                r.sim_time_s, r.mean_frame_ms);
    for (const auto& t : r.targets) {
      std::printf("  %-8s tracked %d/%d frames, worst error %.2f um, frames per view", t.name.c_str(), t.tracked_frames,
                  t.frames, t.max_error_um);
      for (int n : t.view_frames) std::printf(" %d", n);
      if (t.handoffs) std::printf(", back into the high zoom %d times", t.handoffs);
      std::printf("\n");
    }
  }
  std::printf("written:");
  for (const auto& w : j["written"]) std::printf(" %s", w.get<std::string>().c_str());
  std::printf("\n");
  if (j.contains("recording")) {
    const auto& rec = j["recording"];
    std::printf("recorded %llu frame sets (%llu dropped), %llu events, %.1f MB into %s\n",
                (unsigned long long)rec["frames"].get<uint64_t>(), (unsigned long long)rec["dropped"].get<uint64_t>(),
                (unsigned long long)rec["events"].get<uint64_t>(), rec["bytes"].get<uint64_t>() / 1e6,
                rec["dir"].get<std::string>().c_str());
  }
}

void print_assembly(const ex::AssemblyRun& run) {
  const control::AssemblyResult& t = run.task;
  std::printf("  IC from (%.0f, %.0f) um, %.1f deg to (%.0f, %.0f) um, %.1f deg: %s in %.1f s of stage time",
              run.start_um.x, run.start_um.y, run.start_angle_deg, run.goal.center_um.x, run.goal.center_um.y,
              run.goal.angle_deg, t.succeeded ? "placed" : "NOT placed", t.time_s);
  if (t.succeeded)
    std::printf(", %.2f um and %.3f deg off the goal by the truth (vision %.2f um, %.3f deg)", run.truth_error_um,
                run.truth_angle_error_deg, t.placement_error_um, t.angle_error_deg);
  std::printf("\n  legs:");
  for (const control::AssemblyLegReport& l : t.legs)
    std::printf(" %s %.1f s%s", l.name.c_str(), l.time_s, l.ok ? "" : " FAILED");
  std::printf("\n");
  if (!t.succeeded) std::printf("  why: %s\n", t.reason.c_str());
}

nlohmann::json close_recording(record::Recorder& recorder, const ex::DemoResult& r, const std::string& dir) {
  recorder.add_event("task", {{"task", "center IC"}, {"servo", ex::to_json(r.servo)}});
  const record::RecorderStats s = recorder.close();
  return {{"dir", dir},
          {"frames", s.captures - s.captures_dropped},
          {"dropped", s.captures_dropped},
          {"bytes", s.bytes},
          {"events", s.events}};
}

void run_demo_command(const DemoArgs& a) {
  if (a.cycles < 0) throw InputError("demo: --cycles must be 0 or more");
  ex::RigSetup setup;
  setup.rig = a.rig;
  setup.calibrate = ex::calibrate_from_string(a.calibrate);
  setup.seed = a.seed;
  const std::filesystem::path out = make_output_dir(a.out);
  const bool text = !a.json;
  const ex::ExperimentRig rig = ex::make_rig(setup);
  if (text) print_rig(rig);
  ex::DemoOptions o;
  o.sweep_cycles = a.cycles;
  // --record: every capture with its stage position, the tracking run's results, the task's outcome.
  std::unique_ptr<record::Recorder> recorder = a.record.empty() ? nullptr : open_recorder(rig, a.record);
  std::optional<uint64_t> plane;
  if (recorder) o.on_capture = [&](const camera::CameraCapture& c) { plane = recorder->add_capture(c.raw); };
  o.part_model = demo_part_model(rig, a.db.empty() ? rig.rig.parts_db : a.db, text);
  if (text) {
    std::printf(
        "1. selective field of view: find IC in the low zoom and centre it in the high zoom; "
        "2. focus its top in the high zoom\n");
    std::fflush(stdout);
  }
  std::vector<std::string> written;
  DemoLog log;
  o.on_frame = [&](const track::TrackFrame& f, const sim::FrameTruth& truth) {
    if (recorder) recorder->add_track(plane, f);
    log.add(f, truth, text, o.sweep_amplitude_um);
  };
  o.on_snapshot = [&](const std::string& moment, const std::vector<cv::Mat>& views, const track::TrackFrame& f) {
    std::vector<track::TargetModel> sizes(f.targets.size());  // for the box sizes only
    for (size_t k = 0; k < f.targets.size(); ++k) sizes[k].size_um = f.targets[k].size_um;
    cv::Mat row;
    cv::hconcat(ex::annotate_views(views, rig.views, f, sizes), row);
    const std::string path = (out / ("views_" + moment + ".png")).string();
    if (!cv::imwrite(path, row)) throw RuntimeFailure("--out: cannot write " + path);
    written.push_back(path);
  };
  const ex::DemoResult r = ex::run_demo(rig, o);
  nlohmann::json j = result_json(rig, r);
  // 5. One pick and place on the same rig: an IC at a random pose picked with the gripper and placed at a
  // random goal (experiment assembly's first run of this seed).
  std::optional<ex::AssemblyRunsResult> placed;
  if (r.servo.succeeded) {
    if (text) std::printf("5. pick and place: the gripper picks an IC and places it at a goal on the plate\n");
    std::fflush(stdout);
    ex::AssemblyRunsOptions ao;
    ao.runs = 1;
    placed = ex::run_assembly(rig, ao);
    j["assembly"] = ex::to_json(*placed, false);
  }
  if (recorder) j["recording"] = close_recording(*recorder, r, a.record);
  if (!r.servo.path_um.empty()) {
    write_plot(out, rig.rig.name, r, log.series);
    written.push_back((out / "demo.png").string());
  }
  const std::string path = (out / "demo.json").string();
  std::ofstream f(path);
  nlohmann::json full = j;
  full["frames"] = log.frames;
  f << full.dump() << "\n";
  if (!f) throw RuntimeFailure("--out: cannot write " + path);
  written.push_back(path);
  j["written"] = written;
  if (a.json)
    std::cout << j.dump() << "\n";
  else
    print_summary(r, j);
  if (!r.servo.succeeded) throw RuntimeFailure("demo: selective field of view failed: " + r.servo.reason);
  if (placed && text) print_assembly(placed->list.at(0));
  if (placed && placed->succeeded != 1) {
    const control::AssemblyResult& t = placed->list.at(0).task;
    throw RuntimeFailure("demo: the pick and place failed" + (t.reason.empty() ? "" : ": " + t.reason));
  }
}
}  // namespace

void add_demo_command(CLI::App& app) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* c = app.add_subcommand(
      "demo", "The main job on the simulator: centre the IC, track everything, then pick and place an IC");
  c->add_option("--rig", a->rig, "realistic (default), paper or a rig JSON file with \"sim\" cameras");
  c->add_option("--calibrate", a->calibrate, "auto (default), yes, no");
  c->add_option("--out", a->out, "Directory for the views, plots and the JSON log (default out/demo)");
  c->add_option("--seed", a->seed, "Plate and noise seed (default 1)");
  c->add_option("--db", a->db, "Parts database (default: the rig's parts_db); IC is taught into it when missing");
  c->add_option("--cycles", a->cycles, "Sweep cycles of the tracking run, 10 s each (default 3)");
  c->add_option("--record", a->record,
                "Record the cameras, tracking and the task into this directory (docs/record.md)");
  c->add_flag("--json", a->json, "Print one JSON object (the summary; the per-frame log is in demo.json)");
  c->callback([a] { run_demo_command(*a); });
}

}  // namespace multiscope::cli
