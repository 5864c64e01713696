// multiscope calibrate: measure each view's geometry from stage moves.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "multiscope/common/error.h"
#include "multiscope/geometry/view_geometry_json.h"
#include "multiscope/rig/calibration.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/sim/sim_camera.h"
#include "sim_scenes.h"

namespace multiscope::cli {

namespace {
struct CalibrateArgs {
  std::string rig = "realistic", out;
  uint64_t seed = 1;
  int grid = 5, frames = 4;
  bool json = false;
};

void run_calibrate(const CalibrateArgs& a) {
  rig::RigConfig r = rig::load_rig(a.rig);
  for (const auto& c : r.cameras)
    if (c.source != "sim")
      throw InputError("calibrate: camera " + c.name + " is '" + c.source +
                       "': calibrating real cameras needs a stage driver, which this build does not have yet");
  if (r.simulator.empty()) throw InputError(a.rig + ": the rig names no simulator preset");
  const sim::MicroscopeSimulator simulator(sim::optics_preset(r.simulator), bare_plate(a.seed));
  stage::StagePosition at;  // where calibration has moved the simulated stage
  camera::CameraSet cameras = rig::open_rig_cameras(r, sim::camera_sources(
                                                           simulator, [&at] { return at; }, 0));
  const rig::CaptureFn capture = [&](cv::Point2d stage_um) {
    at = {stage_um.x, stage_um.y, 0};
    return cameras.capture().filtered;
  };
  const rig::CalibrationPlan plan = rig::default_plan(r, a.grid, a.frames);
  const auto result = rig::calibrate_views(r, capture, plan);
  const std::vector<geometry::ViewGeometry> truth = simulator.true_views();

  nlohmann::json views = nlohmann::json::array();
  for (size_t v = 0; v < result.size(); ++v) {
    const geometry::ViewGeometry& g = result[v].geometry;
    nlohmann::json j = geometry::view_to_json(g);
    j["residual_px"] = result[v].fit.rms_px;
    j["residual_um"] = result[v].fit.rms_um;
    j["positions"] = result[v].fit.samples;
    j["inliers"] = result[v].fit.inliers;
    if (v < truth.size()) {
      j["scale_error_pct"] = (g.um_per_px() / truth[v].um_per_px() - 1.0) * 100.0;
      j["rotation_error_deg"] = g.rotation_deg() - truth[v].rotation_deg();
      j["center_error_px"] = cv::norm(g.center_px() - truth[v].center_px());
    }
    views.push_back(j);
    r.cameras[v].geometry = g;
    r.cameras[v].calibrated = true;
  }
  if (!a.out.empty()) rig::save_rig(r, a.out);
  if (a.json) {
    nlohmann::json out = {{"views", views}, {"stage_positions", plan.stage_um.size()}};
    if (!a.out.empty()) out["written"] = a.out;
    std::cout << out.dump() << "\n";
    return;
  }
  std::printf("calibrated %zu views from %zu stage positions%s%s\n", views.size(), plan.stage_um.size(),
              a.out.empty() ? "" : ", written to ", a.out.c_str());
  for (const auto& j : views)
    std::printf(
        "  %-6s %9.5f um/px  rot %+8.4f deg  centre (%.3f, %.3f)  residual %.4f px | error: scale %+.5f %%, "
        "rot %+.5f deg, centre %.4f px\n",
        j["name"].get<std::string>().c_str(), j["um_per_px"].get<double>(), j["rotation_deg"].get<double>(),
        j["center_px"][0].get<double>(), j["center_px"][1].get<double>(), j["residual_px"].get<double>(),
        j["scale_error_pct"].get<double>(), j["rotation_error_deg"].get<double>(), j["center_error_px"].get<double>());
}
}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* c = app.add_subcommand("calibrate", "Measure each view's geometry from stage moves");
  c->add_option("--rig", a->rig, "realistic, paper or a rig JSON file (default realistic)");
  c->add_option("--out", a->out, "Write the rig with the measured geometry to this JSON file");
  c->add_option("--seed", a->seed, "Plate texture and noise seed (default 1)");
  c->add_option("--grid", a->grid, "Stage positions: a grid x grid pattern, odd (default 5)");
  c->add_option("--frames", a->frames, "Exposures averaged per position (default 4)");
  c->add_flag("--json", a->json, "Print one JSON object");
  c->callback([a] { run_calibrate(*a); });
}

}  // namespace multiscope::cli
