// multiscope simulate: frames of every view of a rig plus ground truth.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "multiscope/common/error.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/sim/truth.h"
#include "output_dir.h"
#include "sim_scenes.h"

namespace multiscope::cli {

namespace {
struct SimulateArgs {
  std::string rig = "paper", out = "out/sim", motion = "none";
  int frames = 1;
  uint64_t seed = 1;
  double amplitude_um = 500, period_frames = 60;
  bool json = false;
};

void run_simulate(const SimulateArgs& a) {
  if (a.frames < 1) throw InputError("--frames: must be at least 1");
  if (a.motion != "none" && a.motion != "sine") throw InputError("--motion: expected none or sine");
  if (!(a.period_frames > 0)) throw InputError("--period: must be positive");
  const rig::RigConfig r = rig::load_rig(a.rig);
  if (r.simulator.empty()) throw InputError(a.rig + ": the rig names no simulator preset");
  const sim::MicroscopeSimulator simulator(sim::optics_preset(r.simulator), two_parts_and_gripper(a.seed));
  if (size_t(simulator.camera_count()) != r.cameras.size())
    throw InputError(a.rig + ": the rig has " + std::to_string(r.cameras.size()) + " cameras, the simulator " +
                     std::to_string(simulator.camera_count()));
  make_output_dir(a.out);

  const auto t0 = std::chrono::steady_clock::now();
  double render_ms = 0;
  for (int i = 0; i < a.frames; ++i) {
    const double x = a.motion == "sine" ? a.amplitude_um * std::sin(2 * CV_PI * i / a.period_frames) : 0.0;
    const cv::Point2d stage(x, 0);
    const auto t1 = std::chrono::steady_clock::now();
    const std::vector<cv::Mat> views = simulator.render(stage, uint64_t(i));
    render_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    for (size_t v = 0; v < views.size(); ++v) {
      const std::string path = a.out + "/" + r.cameras[v].name + cv::format("_%04d.png", i);
      if (!cv::imwrite(path, views[v])) throw RuntimeFailure(path + ": cannot write");
    }
    nlohmann::json truth = simulator.truth(stage, uint64_t(i));
    truth["stage_um"] = {stage.x, stage.y};
    std::ofstream(a.out + cv::format("/truth_%04d.json", i)) << truth.dump(1) << "\n";
    if (!a.json && (i + 1) % 25 == 0) std::fprintf(stderr, "simulate: frame %d/%d\n", i + 1, a.frames);
  }
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json names = nlohmann::json::array();
  for (const auto& c : r.cameras) names.push_back(c.name);
  if (a.json) {
    std::cout << nlohmann::json{{"frames", a.frames},
                                {"out", a.out},
                                {"views", names},
                                {"pattern", "{view}_{frame:04d}.png, truth_{frame:04d}.json"},
                                {"render_ms_per_frame", render_ms / a.frames},
                                {"total_s", total_s}}
                     .dump()
              << "\n";
  } else {
    std::printf("wrote %d frame(s) of %zu views and their ground truth to %s (render %.2f ms per frame)\n", a.frames,
                r.cameras.size(), a.out.c_str(), render_ms / a.frames);
  }
}
}  // namespace

void add_simulate_command(CLI::App& app) {
  auto a = std::make_shared<SimulateArgs>();
  CLI::App* c = app.add_subcommand("simulate", "Render every view of a rig with ground truth");
  c->add_option("--rig", a->rig, "paper, realistic or a rig JSON file (default paper)");
  c->add_option("--frames", a->frames, "Number of frames (default 1)");
  c->add_option("--out", a->out, "Output directory (default out/sim)");
  c->add_option("--seed", a->seed, "Scene and noise seed (default 1)");
  c->add_option("--motion", a->motion, "Stage motion: none or sine along x (default none)");
  c->add_option("--amplitude", a->amplitude_um, "Sine amplitude, um (default 500)");
  c->add_option("--period", a->period_frames, "Sine period, frames (default 60)");
  c->add_flag("--json", a->json, "Print one JSON object");
  c->callback([a] { run_simulate(*a); });
}

}  // namespace multiscope::cli
