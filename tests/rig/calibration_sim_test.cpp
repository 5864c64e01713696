// Calibration of the realistic simulated rig, whose true geometry the
// simulator knows, through the rig's own filter pipelines.
#include <gtest/gtest.h>

#include <iostream>

#include "multiscope/filter/pipeline.h"
#include "multiscope/rig/calibration.h"
#include "multiscope/sim/microscope.h"

namespace multiscope::rig {
namespace {

void calibrate_preset(const std::string& name) {
  const RigConfig rig = rig_preset(name);
  sim::Scene plate = sim::default_scene(7);
  plate.parts.clear();
  const sim::MicroscopeSimulator simulator(sim::optics_preset(name), plate);
  std::vector<filter::Pipeline> pipes;
  for (const auto& c : rig.cameras) pipes.push_back(filter::Pipeline::parse(c.pipeline));
  uint64_t frame = 0;
  const CaptureFn capture = [&](cv::Point2d s) {
    std::vector<cv::Mat> v = simulator.render(s, ++frame);
    for (size_t i = 0; i < v.size(); ++i) v[i] = pipes[i].apply(v[i]);
    return v;
  };
  const auto result = calibrate_views(rig, capture, default_plan(rig));
  const auto truth = simulator.true_views();
  for (size_t v = 0; v < result.size(); ++v) {
    const geometry::ViewGeometry& g = result[v].geometry;
    const double scale = (g.um_per_px() / truth[v].um_per_px() - 1) * 100;
    const double rot = g.rotation_deg() - truth[v].rotation_deg();
    const double ctr = cv::norm(g.center_px() - truth[v].center_px());
    std::cout << "[ figures  ] " << name << " " << g.name << ": scale error " << scale << " %, rotation error " << rot
              << " deg, centre error " << ctr << " px, residual " << result[v].fit.rms_px << " px\n";
    EXPECT_LE(std::abs(scale), 0.02) << g.name;
    EXPECT_LE(std::abs(rot), 0.01) << g.name;
    EXPECT_LE(ctr, 0.2) << g.name;
  }
}

TEST(CalibrationOnSimulator, RealisticRigWithinTargets) { calibrate_preset("realistic"); }
TEST(CalibrationOnSimulator, PaperRigWithinTargets) { calibrate_preset("paper"); }

}  // namespace
}  // namespace multiscope::rig
