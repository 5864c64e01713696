// multiscope rig show|write: the geometry of each view of a rig.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "multiscope/geometry/view_geometry_json.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/stage/stage_travel_json.h"

namespace multiscope::cli {

namespace {
struct RigArgs {
  std::string rig = "paper", out;
  bool json = false;
};

void run_show(const RigArgs& a) {
  const rig::RigConfig r = rig::load_rig(a.rig);
  if (a.json) {
    nlohmann::json views = nlohmann::json::array();
    for (const auto& c : r.cameras) {
      nlohmann::json v = geometry::view_to_json(c.geometry);
      v["source"] = c.source;
      v["pipeline"] = c.pipeline;
      v["calibrated"] = c.calibrated;
      views.push_back(v);
    }
    std::cout << nlohmann::json{{"name", r.name},
                                {"simulator", r.simulator},
                                {"reference_view", r.cameras[size_t(r.reference_camera())].name},
                                {"views", views},
                                {"stage", stage::travel_to_json(r.stage)}}
                     .dump()
              << "\n";
    return;
  }
  std::printf("rig %s (simulator: %s)\n", r.name.c_str(), r.simulator.empty() ? "none" : r.simulator.c_str());
  for (const auto& c : r.cameras) {
    const auto& g = c.geometry;
    const auto fov = g.fov_um();
    std::printf("  %-6s zoom %.3f  %8.4f um/px  rot %+7.4f deg  centre (%.2f, %.2f) px  fov %.0f x %.0f um  %s%s\n",
                g.name.c_str(), g.zoom, g.um_per_px(), g.rotation_deg(), g.center_px().x, g.center_px().y, fov.width,
                fov.height, c.source.c_str(), c.calibrated ? "  calibrated" : "");
  }
}

void run_write(const RigArgs& a) {
  const rig::RigConfig r = rig::load_rig(a.rig);
  rig::save_rig(r, a.out);
  if (a.json)
    std::cout << nlohmann::json{{"written", a.out}}.dump() << "\n";
  else
    std::printf("wrote %s\n", a.out.c_str());
}
}  // namespace

void add_rig_command(CLI::App& app) {
  auto a = std::make_shared<RigArgs>();
  CLI::App* c = app.add_subcommand("rig", "Show or write a rig configuration");
  c->require_subcommand(1);
  CLI::App* show = c->add_subcommand("show", "The geometry of each view");
  show->add_option("--rig", a->rig, "paper, realistic or a rig JSON file (default paper)");
  show->add_flag("--json", a->json, "Print one JSON object");
  show->callback([a] { run_show(*a); });
  CLI::App* write = c->add_subcommand("write", "Write a preset (or a loaded rig) as a JSON file");
  write->add_option("--rig", a->rig, "paper, realistic or a rig JSON file (default paper)");
  write->add_option("--out", a->out, "Output JSON file")->required();
  write->add_flag("--json", a->json, "Print one JSON object");
  write->callback([a] { run_write(*a); });
}

}  // namespace multiscope::cli
