// multiscope experiment: the paper's Table 2, Table 3, recognition-against-
// rotation figure and selective field of view, re-run on the simulator,
// printed beside the paper's numbers and plotted (gnuplot) into --out; and
// focus (autofocus, depth from focus, Table 2 in focus), pictured as PNGs.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "experiments/focus_figures.h"
#include "experiments/paper_figures.h"
#include "experiments/results_json.h"
#include "gnuplot.h"
#include "multiscope/common/error.h"
#include "output_dir.h"
#include "progress.h"

namespace multiscope::cli {

namespace {
namespace ex = multiscope::experiments;

struct ExperimentArgs {
  std::string name, rig = "realistic", calibrate = "auto", out = "out/experiments";
  uint64_t seed = 1;
  int frames = 10, cycles = 10, runs = 20, random_angles = 20, sweep_step = 1;
  bool json = false, no_plots = false, quiet = false;
};

std::string fmt(const char* f, double x) {
  if (!std::isfinite(x)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  if (!f) throw RuntimeFailure("--out: cannot write " + p.string());
}

// ---- Table 2 ----
void print_table2(const ex::Table2Result& r) {
  std::printf("Table 2 (%s rig%s): distance between two parts in each view\n", r.rig.c_str(),
              r.calibrated ? ", calibrated" : "");
  std::printf("  %-5s %5s | %12s %9s %9s %10s | %12s %9s\n", "view", "zoom", "distance px", "ratio", "expected",
              "error %", "paper px", "paper");
  for (const auto& v : r.views)
    std::printf("  %-5s %5.2f | %12s %9s %9s %10s | %12.3f %9.5f\n", v.name.c_str(), v.zoom,
                fmt("%.4f", v.frames ? v.distance_px : NAN).c_str(), fmt("%.5f", v.frames ? v.ratio : NAN).c_str(),
                fmt("%.5f", v.expected_ratio).c_str(), fmt("%+.4f", v.ratio_error_pct).c_str(), v.paper_distance_px,
                v.paper_ratio);
  std::printf("  distance %.2f um measured, %.2f um true; the paper's error against the zoom ratio: about 0.1 %%\n",
              r.measured_distance_um, r.true_distance_um);
}

void plot_table2(const ex::Table2Result& r, const std::filesystem::path& out) {
  std::ostringstream s;
  s << gnuplot_png_terminal(760, 420) << "set output " << gnuplot_quote((out / "table2.png").string()) << "\n"
    << "set title " << gnuplot_quote("Table 2: distance between two parts per view (" + r.rig + " rig)")
    << " noenhanced\n"
    << "set style data histogram\nset style histogram clustered gap 1\nset style fill solid 0.8 border -1\n"
    << "set ylabel 'distance (px)'\nset yrange [0:*]\nset key top left\nset grid ytics\n"
    << "$d << EOD\n";
  for (const auto& v : r.views)
    s << "x" << fmt("%.1f", v.zoom) << " " << fmt("%.4f", v.distance_px) << " " << v.paper_distance_px << "\n";
  s << "EOD\nplot $d using 2:xtic(1) title 'multiscope' lc rgb '#3060a0', '' using 3 title 'paper' lc rgb '#c0c0c0'\n";
  run_gnuplot(s.str(), "table2 plot");
}

// ---- Table 3 ----
void print_table3(const ex::Table3Result& r) {
  std::printf("Table 3 (%s rig%s): moving distance for a 1000 um stroke, %d frames\n", r.rig.c_str(),
              r.calibrated ? ", calibrated" : "", r.frames);
  std::printf("  %-5s %5s | %10s %9s %9s %10s %8s %5s | %9s\n", "view", "zoom", "moving px", "ratio", "expected",
              "error %", "fit rms", "lost", "paper px");
  for (const auto& v : r.views)
    std::printf("  %-5s %5.2f | %10s %9s %9s %10s %8s %5d | %9.1f\n", v.name.c_str(), v.zoom,
                fmt("%.4f", v.moving_distance_px).c_str(), fmt("%.5f", v.ratio).c_str(),
                fmt("%.5f", v.expected_ratio).c_str(), fmt("%+.4f", v.ratio_error_pct).c_str(),
                fmt("%.3f", v.fit_rms_px).c_str(), v.lost_frames, v.paper_moving_distance_px);
  std::printf("  fused position against the truth: worst %.3f um\n", r.max_error_um);
}

void plot_table3(const ex::Table3Result& r, const ex::ExperimentRig& rig, const std::filesystem::path& out) {
  // The paper's Fig. 15: each view's measured trajectory against the stage input.
  std::ostringstream s;
  const size_t nv = r.views.size();
  s << gnuplot_png_terminal(900, int(260 * nv)) << "set output " << gnuplot_quote((out / "table3.png").string())
    << "\nset multiplot layout " << nv << ",1 title "
    << gnuplot_quote("Table 3 / Fig. 15: part tracked in every view while the stage follows a sine (" + r.rig + ")")
    << " noenhanced\nset grid\nset key top right\n";
  std::ostringstream csv;
  csv << "t_s,stage_command_um,stage_um";
  for (const auto& v : r.views) csv << "," << v.name << "_px";
  csv << "\n";
  for (const auto& smp : r.samples) {
    csv << smp.t_s << "," << smp.stage_command_um << "," << smp.stage_um;
    for (double a : smp.along_px) csv << "," << (std::isfinite(a) ? std::to_string(a) : "");
    csv << "\n";
  }
  write_text(out / "table3_samples.csv", csv.str());
  for (size_t v = 0; v < nv; ++v) {
    // Stage input drawn in the view's pixels (through its geometry), about the
    // measured trajectory's mean, so the two overlay.
    double mean_px = 0, mean_st = 0;
    int n = 0;
    for (const auto& smp : r.samples)
      if (std::isfinite(smp.along_px[v])) mean_px += smp.along_px[v], mean_st += smp.stage_um, ++n;
    if (n) mean_px /= n, mean_st /= n;
    const double px_per_um = r.views[v].expected_ratio / rig.views[0].um_per_px();
    s << "set ylabel " << gnuplot_quote(r.views[v].name + " (px)") << "\n"
      << (v + 1 == nv ? "set xlabel 'time (s)'\n" : "unset xlabel\n") << "$v" << v << " << EOD\n";
    for (const auto& smp : r.samples)
      s << smp.t_s << " " << (std::isfinite(smp.along_px[v]) ? fmt("%.4f", smp.along_px[v] - mean_px) : "NaN") << " "
        << (smp.stage_command_um - mean_st) * px_per_um << "\n";
    s << "EOD\nplot $v" << v << " using 1:3 with lines lc rgb '#c0c0c0' lw 2 title 'stage input', '' using 1:2 with "
      << "points pt 7 ps 0.3 lc rgb '#3060a0' title 'tracked'\n";
  }
  s << "unset multiplot\n";
  run_gnuplot(s.str(), "table3 plot");
}

// ---- Recognition ----
void print_recognition(const ex::RecognitionResult& r) {
  std::printf("Recognition against rotation (%s rig): %d angles\n", r.rig.c_str(), r.angles);
  std::printf("  %-5s %5s | %9s %7s %12s %12s %10s %10s | %s\n", "view", "zoom", "rate %", "trials", "worst at deg",
              "max err px", "max err deg", "search ms", "paper");
  for (const auto& v : r.views)
    std::printf("  %-5s %5.2f | %9.2f %7d %12.1f %12.3f %10.3f %10.2f | > %.0f %% for the most part\n", v.name.c_str(),
                v.zoom, v.rate_pct, v.trials, v.worst_angle_deg, v.max_position_error_px, v.max_angle_error_deg,
                v.mean_search_ms, ex::paper::kRecognitionRatePct);
}

void plot_recognition(const ex::RecognitionResult& r, const std::filesystem::path& out) {
  const size_t nv = r.views.size();
  const int bin_deg = 10;
  std::ostringstream s;
  s << gnuplot_png_terminal(900, 700) << "set output " << gnuplot_quote((out / "recognition.png").string())
    << "\nset multiplot layout 2,1 title " << gnuplot_quote("Recognition against rotation (" + r.rig + " rig)")
    << " noenhanced\nset grid\nset xrange [0:360]\nset xtics 0,30,360\nset key bottom right\n";
  // Rate per 10-degree bin of the sweep and the random poses together.
  s << "set ylabel 'recognised (%)'\nset yrange [0:105]\n$rate << EOD\n";
  for (int b = 0; b < 360; b += bin_deg) {
    s << b + bin_deg / 2.0;
    for (size_t v = 0; v < nv; ++v) {
      int n = 0, k = 0;
      for (const auto& t : r.trials) {
        const double a = std::fmod(std::fmod(t.angle_deg, 360) + 360, 360);
        if (a >= b && a < b + bin_deg && t.score[v] >= 0) ++n, k += t.recognised[v] ? 1 : 0;
      }
      s << " " << (n ? 100.0 * k / n : NAN);
    }
    s << "\n";
  }
  s << "EOD\nplot ";
  for (size_t v = 0; v < nv; ++v)
    s << (v ? ", " : "") << "$rate using 1:" << v + 2 << " with linespoints title " << gnuplot_quote(r.views[v].name);
  s << ", " << ex::paper::kRecognitionRatePct << " with lines dt 2 lc rgb '#808080' title 'paper: > 80 %'\n";
  s << "set ylabel 'best score'\nset xlabel 'part angle (deg)'\nset yrange [0:100]\n$score << EOD\n";
  for (const auto& t : r.trials) {
    s << t.angle_deg;
    for (size_t v = 0; v < nv; ++v) s << " " << t.score[v];
    s << "\n";
  }
  s << "EOD\nplot ";
  for (size_t v = 0; v < nv; ++v)
    s << (v ? ", " : "") << "$score using 1:" << v + 2 << " with points pt 7 ps 0.4 title "
      << gnuplot_quote(r.views[v].name);
  s << "\nunset multiplot\n";
  run_gnuplot(s.str(), "recognition plot");
}

// ---- Servo ----
void print_servo(const ex::ServoRunsResult& r) {
  std::printf("Selective field of view (%s rig): %d runs from random starts in the low-zoom field\n", r.rig.c_str(),
              r.runs);
  std::printf("  %-18s %8s %9s %8s %12s %12s %12s\n", "start (um)", "angle", "result", "time s", "residual px",
              "residual um", "true px");
  for (const auto& x : r.list)
    std::printf("  (%7.1f, %7.1f) %8.1f %9s %8.2f %12.4f %12.4f %12.4f%s%s\n", x.start_um.x, x.start_um.y, x.angle_deg,
                x.succeeded ? "centred" : "FAILED", x.time_s, x.residual_px, x.residual_um, x.true_residual_px,
                x.succeeded ? "" : "  ", x.reason.c_str());
  std::printf("  %d/%d centred, median %.2f s (max %.2f s), residual at most %.4f px / %.4f um (truth: %.4f px)\n",
              r.succeeded, r.runs, r.median_time_s, r.max_time_s, r.max_residual_px, r.max_residual_um,
              r.max_true_residual_px);
}

void plot_servo(const ex::ServoRunsResult& r, const std::filesystem::path& out) {
  std::ostringstream s;
  s << gnuplot_png_terminal(700, 600) << "set output " << gnuplot_quote((out / "servo.png").string()) << "\n"
    << "set title " << gnuplot_quote("Selective field of view: stage paths (" + r.rig + " rig)") << " noenhanced\n"
    << "set xlabel 'stage x (um)'\nset ylabel 'stage y (um)'\nset size ratio -1\nset grid\nunset key\n"
    << "set yrange [*:*] reverse\n$p << EOD\n";
  for (const auto& x : r.list) {
    for (const auto& q : x.path_um) s << q.x << " " << q.y << "\n";
    s << "\n\n";
  }
  s << "EOD\nplot $p using 1:2 with lines lw 1.5, $p using 1:2 every ::0::0 with points pt 7 ps 1 lc rgb '#c03030'\n";
  run_gnuplot(s.str(), "servo plot");
}

// ---- Focus ----
void print_focus(const ex::FocusExperimentResult& r) {
  std::printf(
      "Focus (%s rig): autofocus on an IC's top (in focus at z %.1f um), %zu runs from starts within +-500 um\n",
      r.rig.c_str(), r.truth_z_um, r.runs.size());
  std::printf("  %-10s %9s %9s %7s %7s  %s\n", "start um", "z um", "error um", "frames", "time s", "result");
  for (const auto& x : r.runs)
    std::printf("  %10.1f %9.2f %+9.2f %7d %7.2f  %s\n", x.start_z_um, x.z_um, x.error_um, x.frames, x.time_s,
                x.succeeded ? "focused" : ("FAILED: " + x.reason).c_str());
  std::printf(
      "  %d/%zu focused; error at most %.2f um (median %.2f); frames median %.0f, at most %.0f; stage time median "
      "%.2f s, at most %.2f s\n",
      r.succeeded, r.runs.size(), r.max_error_um, r.median_error_um, r.median_frames, r.max_frames, r.median_time_s,
      r.max_time_s);
  std::printf("Depth from focus: %zu frames from z %.0f to %.0f um (%.1f s)\n", r.sweep_z_um.size(),
              r.sweep_z_um.front(), r.sweep_z_um.back(), r.sweep_time_s);
  for (const auto& h : r.heights)
    std::printf("  %-7s (%s) %8s um, truth %7.1f um, error %s um (height map median %s um)\n", h.surface.c_str(),
                h.view.c_str(), fmt("%.2f", h.measured_um).c_str(), h.truth_um, fmt("%+.2f", h.error_um).c_str(),
                fmt("%.2f", h.map_median_um).c_str());
  if (r.table2_run && !r.table2_in_focus.views.empty())
    std::printf("Table 2 in focus (stage z %.2f um): high zoom ratio error %s %% (at z 0: %s %%)\n", r.table2_z_um,
                fmt("%+.4f", r.table2_in_focus.views.back().ratio_error_pct).c_str(),
                fmt("%+.4f", r.table2_at_zero.views.back().ratio_error_pct).c_str());
}

std::vector<std::string> picture_focus(const ex::FocusExperimentResult& r, const std::filesystem::path& out) {
  const std::string map = (out / "focus_height_map.png").string(), aif = (out / "focus_all_in_focus.png").string();
  const double lo = r.sweep_z_um.front(), hi = r.sweep_z_um.back();
  ex::write_png(map, ex::height_map_picture(r.map, lo, hi, "height (in-focus z), high zoom, " + r.rig + " rig"));
  ex::write_png(aif, ex::all_in_focus_picture(r.map.all_in_focus, r.single_frame,
                                              "one frame, z " + fmt("%.0f", r.single_frame_z_um) + " um"));
  return {map, aif};
}

void print_assembly(const ex::AssemblyRunsResult& r) {
  std::printf("Assembly (%s rig): %d pick-and-place runs, random part poses and goals; mount z %.2f um\n",
              r.rig.c_str(), r.runs, r.mount_z_origin_um);
  for (const auto& x : r.list)
    std::printf("  run %2d: %-9s truth %7s um %6s deg, vision %7s um, %6.2f s  %s\n", x.run,
                x.task.succeeded ? "placed" : "FAILED", fmt("%.2f", x.truth_error_um).c_str(),
                fmt("%.3f", x.truth_angle_error_deg).c_str(), fmt("%.2f", x.task.placement_error_um).c_str(),
                x.task.time_s, x.task.reason.c_str());
  std::printf(
      "  %d/%d within 5 um and 0.5 deg; placement median %s um (max %s), angle median %s deg (max %s), "
      "cycle median %s s (max %s)\n",
      r.succeeded, r.runs, fmt("%.2f", r.placement_median_um).c_str(), fmt("%.2f", r.placement_max_um).c_str(),
      fmt("%.3f", r.angle_median_deg).c_str(), fmt("%.3f", r.angle_max_deg).c_str(),
      fmt("%.1f", r.cycle_median_s).c_str(), fmt("%.1f", r.cycle_max_s).c_str());
}

// The jaws' executed paths (plate um, one line per run; the planned waypoints as points) beside the placement
// errors by the truth against the goal's 5 um and 0.5 deg.
void plot_assembly(const ex::AssemblyRunsResult& r, const std::filesystem::path& out) {
  std::ostringstream s;
  s << gnuplot_png_terminal(1200, 560) << "set output " << gnuplot_quote((out / "assembly.png").string()) << "\n"
    << "set multiplot layout 1,2 title " << gnuplot_quote("Pick and place (" + r.rig + " rig)") << " noenhanced\n"
    << "$e << EOD\n";
  for (const auto& x : r.list)
    if (x.task.succeeded) s << x.truth_error_um << " " << x.truth_angle_error_deg << "\n";
  s << "EOD\n$p << EOD\n";
  for (const auto& x : r.list) {
    for (const auto& q : x.task.executed_path) s << q.x << " " << q.y << "\n";
    s << "\n\n";
  }
  s << "EOD\n$w << EOD\n";
  for (const auto& x : r.list)
    for (const auto& q : x.task.planned_path) s << q.x << " " << q.y << "\n";
  s << "EOD\nset title 'the jaws tip, executed (lines) and planned (points)'\nset xlabel 'plate x (um)'\n"
    << "set ylabel 'plate y (um)'\nset size ratio -1\nset grid\nunset key\nset yrange [*:*] reverse\n"
    << "plot $p using 1:2 with lines lw 1, $w using 1:2 with points pt 7 ps 0.6 lc rgb '#c03030'\n"
    << "set size noratio\nset yrange [0:" << std::max(0.6, 1.1 * r.angle_max_deg) << "] noreverse\n"
    << "set xrange [0:" << std::max(6.0, 1.1 * r.placement_max_um) << "]\n"
    << "set title 'placement error (truth), runs completed'\nset xlabel 'position (um)'\n"
    << "set ylabel 'angle (deg)'\nset arrow from 5,0 to 5,0.5 nohead dt 2\nset arrow from 0,0.5 to 5,0.5 nohead dt 2\n"
    << "plot $e using 1:2 with points pt 7 ps 1\nunset multiplot\n";
  run_gnuplot(s.str(), "assembly plot");
}

void check_args(const ExperimentArgs& a) {
  static const char* kNames[] = {"table2", "table3", "recognition", "servo", "focus", "assembly", "all"};
  bool known = false;
  for (const char* n : kNames) known = known || a.name == n;
  if (!known)
    throw InputError("experiment: unknown experiment '" + a.name +
                     "' (table2, table3, recognition, servo, focus, assembly, all)");
  if (a.frames < 1 || a.cycles < 1 || a.runs < 1 || a.random_angles < 0 || a.sweep_step < 0 || a.sweep_step > 360)
    throw InputError(
        "experiment: --frames, --cycles and --runs must be at least 1; --random-angles at least 0; "
        "--sweep-step 0..360");
}

void print_written(const std::vector<std::string>& written) {
  if (written.empty()) return;
  std::printf("written:");
  for (const auto& w : written) std::printf(" %s", w.c_str());
  std::printf("\n");
}

void run_experiment(const ExperimentArgs& a) {
  check_args(a);
  ex::RigSetup setup;
  setup.rig = a.rig;
  setup.calibrate = ex::calibrate_from_string(a.calibrate);
  setup.seed = a.seed;
  const bool plots = !a.no_plots;
  const std::filesystem::path out(a.out);
  if (plots) make_output_dir(a.out);
  const ex::ExperimentRig rig = ex::make_rig(setup);
  nlohmann::json j = {{"rig", ex::rig_json(rig)}};
  const bool all = a.name == "all";
  auto section = [&](const char* name, const nlohmann::json& v) {
    if (all)
      j[name] = v;
    else
      for (auto it = v.begin(); it != v.end(); ++it) j[it.key()] = it.value();
  };
  std::vector<std::string> written;
  if (all || a.name == "table2") {
    ex::Table2Options o;
    o.frames = a.frames;
    const auto r = ex::run_table2(rig, o);
    section("table2", ex::to_json(r));
    if (!a.json) print_table2(r);
    if (plots) plot_table2(r, out), written.push_back((out / "table2.png").string());
  }
  if (all || a.name == "table3") {
    ex::Table3Options o;
    o.cycles = a.cycles;
    o.progress = progress_printer("table3 frames", !a.quiet);
    const auto r = ex::run_table3(rig, o);
    section("table3", ex::to_json(r));
    if (!a.json) print_table3(r);
    if (plots) plot_table3(r, rig, out), written.push_back((out / "table3.png").string());
  }
  if (all || a.name == "recognition") {
    ex::RecognitionOptions o;
    o.random_angles = a.random_angles;
    o.sweep_step_deg = a.sweep_step;
    o.progress = progress_printer("recognition poses", !a.quiet);
    const auto r = ex::run_recognition(rig, o);
    section("recognition", ex::to_json(r));
    if (!a.json) print_recognition(r);
    if (plots) plot_recognition(r, out), written.push_back((out / "recognition.png").string());
  }
  if (all || a.name == "servo") {
    ex::ServoRunsOptions o;
    o.runs = a.runs;
    o.progress = progress_printer("servo runs", !a.quiet);
    const auto r = ex::run_servo(rig, o);
    section("servo", ex::to_json(r));
    if (!a.json) print_servo(r);
    if (plots) plot_servo(r, out), written.push_back((out / "servo.png").string());
  }
  if (all || a.name == "focus") {
    ex::FocusExperimentOptions o;
    o.runs = a.runs;
    o.progress = progress_printer("focus runs", !a.quiet);
    const auto r = ex::run_focus(rig, o);
    section("focus", ex::to_json(r));
    if (!a.json) print_focus(r);
    if (plots)
      for (const auto& w : picture_focus(r, out)) written.push_back(w);
  }
  if (a.name == "assembly") {  // not in "all": its runs take minutes
    ex::AssemblyRunsOptions o;
    o.runs = a.runs;
    o.progress = progress_printer("assembly runs", !a.quiet);
    const auto r = ex::run_assembly(rig, o);
    section("assembly", ex::to_json(r));
    if (!a.json) print_assembly(r);
    if (plots) plot_assembly(r, out), written.push_back((out / "assembly.png").string());
  }
  if (plots) {
    write_text(out / (a.name + ".json"), j.dump(2) + "\n");
    written.push_back((out / (a.name + ".json")).string());
  }
  j["written"] = written;
  if (a.json)
    std::cout << j.dump() << "\n";
  else
    print_written(written);
}
}  // namespace

void add_experiment_command(CLI::App& app) {
  auto a = std::make_shared<ExperimentArgs>();
  CLI::App* c = app.add_subcommand("experiment", "Re-run the paper's experiments on the simulator");
  c->add_option("NAME", a->name, "table2, table3, recognition, servo, focus, assembly, or all (all but assembly)")
      ->required();
  c->add_option("--rig", a->rig, "realistic (default), paper or a rig JSON file with \"sim\" cameras");
  c->add_option("--calibrate", a->calibrate, "auto (default: unless the rig is paper or already calibrated), yes, no");
  c->add_option("--out", a->out, "Directory for the plots and the results JSON (default out/experiments)");
  c->add_option("--seed", a->seed, "Plate, noise and random poses seed (default 1)");
  c->add_option("--frames", a->frames, "table2: frames averaged (default 10)");
  c->add_option("--cycles", a->cycles, "table3: sine cycles (default 10)");
  c->add_option("--runs", a->runs, "servo, focus, assembly: runs from random starts (default 20)");
  c->add_option("--random-angles", a->random_angles, "recognition: seeded random poses (default 20)");
  c->add_option("--sweep-step", a->sweep_step, "recognition: sweep 0..359 in these degree steps, 0 = none (default 1)");
  c->add_flag("--no-plots", a->no_plots, "Write nothing into --out");
  c->add_flag("--quiet", a->quiet, "No progress on stderr");
  c->add_flag("--json", a->json, "Print one JSON object");
  c->callback([a] { run_experiment(*a); });
}

}  // namespace multiscope::cli
