// multiscope parts add|list|show|remove|teach|init: the parts database
// (docs/db.md). The default file is parts.sqlite in the working directory,
// the rig config's default; --db names another.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "commands.h"
#include "experiments/demo_part.h"
#include "multiscope/camera/memory_source.h"
#include "multiscope/common/error.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/image/grey.h"
#include "multiscope/match/scale_range.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/sim/sim_camera.h"
#include "quiet_stderr.h"

namespace multiscope::cli {

namespace ex = multiscope::experiments;

namespace {
using nlohmann::json;

struct PartsArgs {
  std::string db = "parts.sqlite";
  bool json = false;
  std::string name, description, size_um, grasp_um, notes;
  double height_um = 0, lead_height_um = 0, lead_span_um = 0;  // 0: not given
  std::string rig = "paper", view, roi, scales = "1:1";
  std::vector<std::string> images;
  bool sim = false;
  uint64_t seed = 1;
};

cv::Point2d parse_pair(const std::string& text, const std::string& option) {
  std::istringstream s(text);
  double a = 0, b = 0;
  char comma = 0, rest = 0;
  if (!(s >> a >> comma >> b) || comma != ',' || (s >> rest) || !std::isfinite(a) || !std::isfinite(b))
    throw InputError(option + " '" + text + "': expected two numbers, A,B");
  return {a, b};
}

json region_json(const cv::RotatedRect& r) {
  return {{"center_px", {r.center.x, r.center.y}},
          {"size_px", {r.size.width, r.size.height}},
          {"angle_deg", 0.0 - r.angle}};  // counter-clockwise, as every angle the CLI prints
}

json views_json(const db::TaughtModels& m) {
  json views = json::array();
  for (const auto& v : m.views)
    views.push_back({{"view", v.view_name},
                     {"view_index", v.view_index},
                     {"zoom", v.zoom},
                     {"model_size_px", {v.model_size_px.width, v.model_size_px.height}},
                     {"region", region_json(v.region_px)},
                     {"center_offset_px", {v.center_offset_px.x, v.center_offset_px.y}},
                     {"source_png_bytes", v.source_png.size()},
                     {"model_file_bytes", v.model_file.size()}});
  return views;
}

void print_views(const db::TaughtModels& m) {
  for (const auto& v : m.views)
    std::printf("    %-6s zoom %.3f  model %d x %d px  region centre (%.2f, %.2f) %.1f x %.1f px, angle %.2f deg\n",
                v.view_name.c_str(), v.zoom, v.model_size_px.width, v.model_size_px.height, v.region_px.center.x,
                v.region_px.center.y, v.region_px.size.width, v.region_px.size.height, 0.0 - v.region_px.angle);
}

void run_add(const PartsArgs& a) {
  db::NewPart p;
  p.name = a.name;
  p.description = a.description;
  const cv::Point2d size = parse_pair(a.size_um, "--size-um");
  p.size_um = {size.x, size.y};
  if (!a.grasp_um.empty()) p.grasp_um = parse_pair(a.grasp_um, "--grasp-um");
  p.notes = a.notes;
  if (a.height_um > 0)  // the leads' span defaults to the body's width (a part without leads)
    p.shape = db::PartShape{a.height_um, a.lead_height_um, a.lead_span_um > 0 ? a.lead_span_um : p.size_um.height};
  else if (a.lead_height_um > 0 || a.lead_span_um > 0)
    throw InputError("--lead-height-um and --lead-span-um need the part's --height-um");
  db::PartsDb parts = db::PartsDb::open(a.db);
  parts.add(p);
  if (a.json)
    std::cout << json{{"added", p.name}, {"db", a.db}}.dump() << "\n";
  else
    std::printf("added part %s (%g x %g um) to %s\n", p.name.c_str(), p.size_um.width, p.size_um.height, a.db.c_str());
}

void run_list(const PartsArgs& a) {
  const db::PartsDb parts = db::PartsDb::open(a.db, db::PartsDb::Access::read_only);
  const auto all = parts.list();
  if (a.json) {
    json list = json::array();
    for (const auto& p : all)
      list.push_back({{"name", p.name},
                      {"description", p.description},
                      {"size_um", {p.size_um.width, p.size_um.height}},
                      {"created", p.created_utc},
                      {"zooms", p.zooms}});
    std::cout << json{{"db", a.db}, {"parts", list}}.dump() << "\n";
    return;
  }
  std::printf("%zu part(s) in %s\n", all.size(), a.db.c_str());
  for (const auto& p : all) {
    std::string zooms;
    for (double z : p.zooms) zooms += (zooms.empty() ? "" : ", ") + cv::format("%g", z);
    std::printf("  %-16s %8g x %-8g um  models: %-16s %s\n", p.name.c_str(), p.size_um.width, p.size_um.height,
                zooms.empty() ? "none" : zooms.c_str(), p.description.c_str());
  }
}

void run_show(const PartsArgs& a) {
  const db::PartsDb parts = db::PartsDb::open(a.db, db::PartsDb::Access::read_only);
  const db::Part p = parts.get(a.name);
  if (a.json) {
    json j = {{"name", p.name},
              {"description", p.description},
              {"size_um", {p.size_um.width, p.size_um.height}},
              {"created", p.created_utc},
              {"grasp_um", p.grasp_um ? json{p.grasp_um->x, p.grasp_um->y} : json(nullptr)},
              {"notes", p.notes},
              {"height_um", p.shape ? json(p.shape->height_um) : json(nullptr)},
              {"lead_height_um", p.shape ? json(p.shape->lead_height_um) : json(nullptr)},
              {"lead_span_um", p.shape ? json(p.shape->lead_span_um) : json(nullptr)},
              {"model_angle_deg", p.models ? json(p.models->angle_deg) : json(nullptr)},
              {"views", p.models ? views_json(*p.models) : json::array()}};
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("part %s%s%s\n", p.name.c_str(), p.description.empty() ? "" : ": ", p.description.c_str());
  std::printf("  size %g x %g um (length x width), created %s\n", p.size_um.width, p.size_um.height,
              p.created_utc.c_str());
  if (p.grasp_um)
    std::printf("  grasp point (%g, %g) um in the part frame\n", p.grasp_um->x, p.grasp_um->y);
  else
    std::printf("  grasp point: not set\n");
  if (p.shape)
    std::printf("  height %g um, leads %g um high across %g um\n", p.shape->height_um, p.shape->lead_height_um,
                p.shape->lead_span_um);
  else
    std::printf("  heights: not set (assembly needs them)\n");
  if (!p.notes.empty()) std::printf("  notes: %s\n", p.notes.c_str());
  if (!p.models) {
    std::printf("  models: none (not taught)\n");
    return;
  }
  std::printf("  models (taught at world angle %.2f deg):\n", p.models->angle_deg);
  print_views(*p.models);
}

void run_remove(const PartsArgs& a) {
  db::PartsDb parts = db::PartsDb::open(a.db, db::PartsDb::Access::read_write_existing);
  parts.remove(a.name);
  if (a.json)
    std::cout << json{{"removed", a.name}, {"db", a.db}}.dump() << "\n";
  else
    std::printf("removed part %s from %s\n", a.name.c_str(), a.db.c_str());
}

int resolve_view(const rig::RigConfig& r, const std::string& view) {
  for (size_t i = 0; i < r.cameras.size(); ++i)
    if (r.cameras[i].name == view) return int(i);
  size_t used = 0;
  int index = -1;
  try {
    index = std::stoi(view, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != view.size() || index < 0 || size_t(index) >= r.cameras.size())
    throw InputError("--view '" + view + "': not a camera of the rig (0.." + std::to_string(r.cameras.size() - 1) +
                     " or a camera name)");
  return index;
}

void run_teach(const PartsArgs& a) {
  // Everything that can be checked without the database first, so bad input
  // leaves the file untouched.
  const cv::RotatedRect roi = db::parse_roi(a.roi);
  const match::ScaleRange scales = match::parse_scale_range(a.scales, "--scales");
  if (a.sim == !a.images.empty()) throw InputError("teach: give either --sim or one --image per camera");
  const rig::RigConfig r = rig::load_rig(a.rig);
  const int view = resolve_view(r, a.view);
  db::PartsDb parts = db::PartsDb::open(a.db, db::PartsDb::Access::read_write_existing);
  const db::Part part = parts.get(a.name);
  // Models are cut from the frames as the tracker sees them: through the
  // rig's cameras and their pipelines, from the simulator or the images.
  std::optional<camera::CameraSet> cameras;
  if (a.sim) {
    if (r.simulator.empty()) throw InputError(a.rig + ": the rig names no simulator preset for --sim");
    const sim::MicroscopeSimulator simulator(sim::optics_preset(r.simulator), sim::default_scene(a.seed));
    if (size_t(simulator.camera_count()) != r.cameras.size())
      throw InputError(a.rig + ": the rig has " + std::to_string(r.cameras.size()) + " cameras, the simulator " +
                       std::to_string(simulator.camera_count()));
    std::vector<std::unique_ptr<camera::FrameSource>> sources;
    const sim::SimSources sim_source = sim::camera_sources(
        simulator, [] { return stage::StagePosition{}; }, 0);
    for (size_t k = 0; k < r.cameras.size(); ++k) sources.push_back(sim_source(int(k)));
    cameras.emplace(rig::rig_cameras(r, std::move(sources)));
  } else {
    if (a.images.size() != r.cameras.size())
      throw InputError("--image: " + std::to_string(a.images.size()) + " image(s) for the rig's " +
                       std::to_string(r.cameras.size()) + " cameras (one per camera, in camera order)");
    std::vector<std::unique_ptr<camera::FrameSource>> sources;
    for (const auto& path : a.images) {
      const QuietStderr quiet;  // the codecs' own complaints: we report one line
      sources.push_back(std::make_unique<camera::MemorySource>(std::vector<cv::Mat>{image::read_grey8(path)}, path));
    }
    cameras.emplace(rig::rig_cameras(r, std::move(sources)));
  }
  const std::vector<cv::Mat> frames = cameras->capture().filtered;
  std::vector<geometry::ViewGeometry> views;
  for (const auto& c : r.cameras) views.push_back(c.geometry);
  const db::TaughtModels taught = db::teach_from_view(a.name, frames, views, view, roi, part.size_um, scales);
  parts.set_models(a.name, taught);
  if (a.json) {
    std::cout << json{{"taught", a.name},
                      {"db", a.db},
                      {"from_view", r.cameras[size_t(view)].name},
                      {"angle_deg", taught.angle_deg},
                      {"views", views_json(taught)}}
                     .dump()
              << "\n";
    return;
  }
  std::printf("taught part %s from view %s: %zu of %zu views have a model\n", a.name.c_str(),
              r.cameras[size_t(view)].name.c_str(), taught.views.size(), views.size());
  print_views(taught);
}

void run_init(const PartsArgs& a) {
  const rig::RigConfig r = rig::load_rig(a.rig);
  if (r.simulator.empty()) throw InputError(a.rig + ": the rig names no simulator preset for the demo part");
  db::PartsDb parts = db::PartsDb::open(a.db);
  const bool added = ex::ensure_demo_part(
      parts, r, sim::MicroscopeSimulator(sim::optics_preset(r.simulator), sim::default_scene(a.seed)));
  if (a.json)
    std::cout << json{{"db", a.db}, {"part", ex::kDemoPartName}, {"added", added}}.dump() << "\n";
  else
    std::printf("%s: part %s %s\n", a.db.c_str(), ex::kDemoPartName, added ? "taught and added" : "already present");
}

CLI::App* sub(CLI::App* parent, const std::shared_ptr<PartsArgs>& a, const char* name, const char* help) {
  CLI::App* c = parent->add_subcommand(name, help);
  c->add_option("--db", a->db, "Parts database file (default parts.sqlite in the working directory)");
  c->add_flag("--json", a->json, "Print one JSON object");
  return c;
}
}  // namespace

void add_parts_command(CLI::App& app) {
  auto a = std::make_shared<PartsArgs>();
  CLI::App* c = app.add_subcommand("parts", "The parts database: add, list, show, remove and teach parts");
  c->require_subcommand(1);

  CLI::App* add = sub(c, a, "add", "Add a part (teach its models with parts teach)");
  add->add_option("name", a->name, "Part name (unique)")->required();
  add->add_option("--size-um", a->size_um, "Physical size, length,width in um")->required();
  add->add_option("--description", a->description, "One line about the part");
  add->add_option("--grasp-um", a->grasp_um,
                  "Grasp point x,y in um in the part frame (centre 0,0; x along the length)");
  add->add_option("--notes", a->notes, "Free text");
  add->add_option("--height-um", a->height_um, "The part's top over the plate (assembly grips below it)")
      ->check(CLI::PositiveNumber);
  add->add_option("--lead-height-um", a->lead_height_um, "The leads' top over the plate (0: no leads)")
      ->check(CLI::NonNegativeNumber);
  add->add_option("--lead-span-um", a->lead_span_um, "Across the leads (default: the body's width)")
      ->check(CLI::PositiveNumber);
  add->callback([a] { run_add(*a); });

  sub(c, a, "list", "List the parts")->callback([a] { run_list(*a); });

  CLI::App* show = sub(c, a, "show", "A part's size, grasp point, notes and per-view models");
  show->add_option("name", a->name, "Part name")->required();
  show->callback([a] { run_show(*a); });

  CLI::App* remove = sub(c, a, "remove", "Remove a part and its models");
  remove->add_option("name", a->name, "Part name")->required();
  remove->callback([a] { run_remove(*a); });

  CLI::App* teach = sub(c, a, "teach", "Teach a part's models for every view from one ROI in one view");
  teach->add_option("name", a->name, "Part name (added before)")->required();
  teach->add_option("--rig", a->rig, "paper, realistic or a rig JSON file (default paper)");
  teach->add_option("--view", a->view, "The view the ROI is in: index or camera name")->required();
  teach->add_option("--roi", a->roi, "x,y,w,h[,angle_deg]: pixel rectangle, optionally turned ccw about its centre")
      ->required();
  teach->add_option("--image", a->images, "One frame per camera, in camera order");
  teach->add_flag("--sim", a->sim, "Render the rig's simulator at the stage origin instead");
  teach->add_option("--seed", a->seed, "Simulator scene seed for --sim (default 1)");
  teach->add_option("--scales", a->scales,
                    "Scale range the models are made for, e.g. 0.9:1.1 for a zoom that may be turned (default 1:1)");
  teach->callback([a] { run_teach(*a); });

  CLI::App* init = sub(c, a, "init", "Create the database if missing, with the demo part IC taught from the simulator");
  init->add_option("--rig", a->rig, "paper, realistic or a rig JSON file with a simulator (default paper)");
  init->add_option("--seed", a->seed, "Simulator scene seed (default 1)");
  init->callback([a] { run_init(*a); });
}

}  // namespace multiscope::cli
