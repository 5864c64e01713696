// multiscope track: one target through any frame source (file:, video:,
// device:, replay:), from a box in the first frame or a part's model in the
// parts database. The tracking is track::SequenceTracker's; this shell opens
// the source, makes the model, and prints, draws and plots the results.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "commands.h"
#include "gnuplot.h"
#include "multiscope/common/error.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/record/replay_source.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/track/sequence_tracker.h"
#include "output_dir.h"
#include "quiet_stderr.h"

namespace multiscope::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct TrackArgs {
  std::string source, init, part, db, view, angles = "-180:180", pipeline, out;
  bool pipeline_given = false, json = false;
};

// The source, and the recorded camera's pipeline and parts database when it replays one.
struct OpenedSource {
  std::unique_ptr<camera::FrameSource> source;
  std::string camera;  // the replayed camera ("" for other sources)
  std::optional<rig::RigConfig> recorded_rig;
};

OpenedSource open_track_source(const TrackArgs& a) {
  OpenedSource s;
  if (!record::is_replay_uri(a.source)) {
    s.source = quietly([&] { return rig::open_camera_source(a.source); });
    return s;
  }
  record::ReplayUri u = record::parse_replay_uri(a.source);
  if (!u.camera.empty() && !a.view.empty() && a.view != u.camera)
    throw InputError("--view " + a.view + ": the source already names camera " + u.camera);
  if (u.camera.empty()) u.camera = a.view;
  s.source = record::open_replay(record::replay_uri(u));
  s.camera = static_cast<const record::ReplaySource&>(*s.source).metadata().name;
  if (s.camera.empty()) s.camera = u.camera.empty() ? record::recorded_cameras(u.dir).at(0) : u.camera;
  std::error_code ec;
  if (fs::is_regular_file(fs::path(u.dir) / "rig.json", ec)) s.recorded_rig = rig::replay_rig(u.dir);
  return s;
}

cv::Rect parse_box(const std::string& text, cv::Size frame) {
  int x = 0, y = 0, w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d,%d,%d,%d%c", &x, &y, &w, &h, &tail) != 4)
    throw InputError("--init " + text + ": expected X,Y,W,H in pixels (top-left corner and size)");
  if (w <= 0 || h <= 0) throw InputError("--init " + text + ": the box's width and height must be positive");
  const cv::Rect box(x, y, w, h);
  if ((box & cv::Rect({0, 0}, frame)) != box)
    throw InputError("--init " + text + ": the box lies outside the " + std::to_string(frame.width) + "x" +
                     std::to_string(frame.height) + " frame");
  return box;
}

// The part's model for one view: --view by name or index, else the replayed
// camera's, else its only one.
const db::ViewModel& part_view(const db::Part& p, const std::string& view, const std::string& camera) {
  if (!p.models || p.models->views.empty()) throw InputError("--part " + p.name + ": the part has not been taught");
  std::string names;
  for (const auto& v : p.models->views) names += (names.empty() ? "" : ", ") + v.view_name;
  const std::string want = view.empty() ? camera : view;
  for (const auto& v : p.models->views)
    if (!want.empty() && (v.view_name == want || std::to_string(v.view_index) == want)) return v;
  if (want.empty() && p.models->views.size() == 1) return p.models->views[0];
  throw InputError("--part " + p.name + ": " +
                   (want.empty() ? "models for several views (" + names + "): choose one with --view"
                                 : "no model for view " + want + " (it has " + names + ")"));
}

std::vector<cv::Point2f> box_corners(double x, double y, double angle_deg, cv::Size size) {
  const cv::RotatedRect r(cv::Point2f(float(x), float(y)), cv::Size2f(float(size.width), float(size.height)),
                          float(-angle_deg));  // RotatedRect turns clockwise
  cv::Point2f p[4];
  r.points(p);
  return {p, p + 4};
}

void write_annotated(const fs::path& out, uint64_t i, const cv::Mat& frame, const track::SequenceStep& s,
                     cv::Size model) {
  cv::Mat c;
  cv::cvtColor(frame, c, cv::COLOR_GRAY2BGR);
  const cv::Scalar colour = s.found ? cv::Scalar(40, 200, 40) : cv::Scalar(60, 60, 220);
  const auto p = box_corners(s.x_px, s.y_px, s.angle_deg, model);
  for (int k = 0; k < 4; ++k) cv::line(c, p[size_t(k)], p[size_t(k + 1) % 4], colour, 1, cv::LINE_AA);
  cv::drawMarker(c, cv::Point(int(std::lround(s.x_px)), int(std::lround(s.y_px))), colour, cv::MARKER_CROSS, 9);
  char label[128];
  std::snprintf(label, sizeof label, "frame %llu  %s  x %.2f y %.2f  %.2f deg  score %.0f", (unsigned long long)i,
                s.found ? "found" : "lost", s.x_px, s.y_px, s.angle_deg, s.score);
  cv::putText(c, label, {8, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, colour, 1, cv::LINE_AA);
  char name[32];
  std::snprintf(name, sizeof name, "frame_%05llu.png", (unsigned long long)i);
  const std::string path = (out / name).string();
  if (!cv::imwrite(path, c)) throw InputError("--out: cannot write " + path);
}

void plot(const fs::path& out, const nlohmann::json& frames, const std::string& source) {
  std::ostringstream s;
  s << gnuplot_png_terminal(900, 720) << "set output " << gnuplot_quote((out / "track.png").string()) << "\n"
    << "set multiplot layout 3,1 title " << gnuplot_quote("multiscope track: " + source) << " noenhanced\n"
    << "set grid\nunset key\nset xlabel 'frame'\n$d << EOD\n";
  for (const auto& f : frames)
    if (f["found"].get<bool>()) s << f["index"] << " " << f["x"] << " " << f["y"] << " " << f["angle"] << "\n";
  s << "EOD\nset ylabel 'x (px)'\nplot $d using 1:2 with lines\nset ylabel 'y (px)'\nplot $d using 1:3 with lines\n"
    << "set ylabel 'angle (deg)'\nplot $d using 1:4 with lines\nunset multiplot\n";
  run_gnuplot(s.str(), "track plot");
}

struct Setup {
  track::SequenceTracker tracker;
  cv::Size model_size;
};

Setup make_tracker(const TrackArgs& a, const OpenedSource& src, const cv::Mat& first) {
  track::SequenceTrackerOptions o;
  o.angles = match::parse_angle_range(a.angles, "--angles");
  match::ModelOptions mo;
  mo.angles = o.angles;
  if (!a.init.empty()) {
    const cv::Rect box = parse_box(a.init, first.size());
    match::NccModel model = [&] {
      try {
        return match::NccModel::create(first(box), {}, mo);
      } catch (const InputError& e) {
        throw InputError("--init " + a.init + ": no model from this box (" + e.what() + ")");
      }
    }();
    const track::SequencePose start{box.x + (box.width - 1) / 2.0, box.y + (box.height - 1) / 2.0, 0};
    return {track::SequenceTracker(std::move(model), o, start), box.size()};
  }
  const std::string db_path = !a.db.empty() ? a.db : src.recorded_rig ? src.recorded_rig->parts_db : "parts.sqlite";
  const db::PartsDb parts = db::PartsDb::open(db_path, db::PartsDb::Access::read_only);
  const db::Part part = parts.get(a.part);
  const db::ViewModel& vm = part_view(part, a.view, src.camera);
  match::NccModel model = match::NccModel::deserialize(vm.model_file, "--part " + a.part);
  if (!model.options().angles.covers(o.angles))
    throw InputError("--part " + a.part + ": its model was taught for fewer angles than --angles " + a.angles);
  if (model.width() > first.cols || model.height() > first.rows)
    throw InputError("--part " + a.part + ": its model is larger than the frames");
  const cv::Size size = vm.model_size_px;
  return {track::SequenceTracker(std::move(model), o), size};
}

void run_track(const TrackArgs& a) {
  if (a.init.empty() == a.part.empty()) throw InputError("track: give --init X,Y,W,H or --part NAME (one of them)");
  OpenedSource src = open_track_source(a);
  std::optional<camera::Frame> f = quietly([&] { return src.source->read(); });
  if (!f) throw InputError("--source " + a.source + ": no frames (the sequence is empty)");
  std::string pipeline_text = a.pipeline;
  if (!a.pipeline_given && src.recorded_rig)
    for (const auto& c : src.recorded_rig->cameras)
      if (c.name == src.camera) pipeline_text = c.pipeline;            // the recorded camera's own
  filter::Pipeline pipeline = filter::Pipeline::parse(pipeline_text);  // stateful: its notch filters learn
  cv::Mat frame = pipeline.apply(f->image);
  Setup setup = make_tracker(a, src, frame);
  fs::path out;
  if (!a.out.empty()) out = make_output_dir(a.out);
  nlohmann::json frames = nlohmann::json::array();
  double total_ms = 0;
  int lost = 0;
  auto last_progress = Clock::now();
  for (uint64_t i = 0; f; ++i) {
    const auto t0 = Clock::now();
    if (i > 0) frame = pipeline.apply(f->image);
    const track::SequenceStep s = setup.tracker.update(frame, f->timestamp_s);
    total_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    lost += s.found ? 0 : 1;
    frames.push_back({{"index", i},
                      {"found", s.found},
                      {"x", s.found ? nlohmann::json(s.x_px) : nlohmann::json(nullptr)},
                      {"y", s.found ? nlohmann::json(s.y_px) : nlohmann::json(nullptr)},
                      {"angle", s.found ? nlohmann::json(s.angle_deg) : nlohmann::json(nullptr)},
                      {"score", s.score}});
    if (!out.empty()) write_annotated(out, i, frame, s, setup.model_size);
    if (Clock::now() - last_progress > std::chrono::seconds(2)) {
      std::fprintf(stderr, "track: %llu frames, %d lost\n", (unsigned long long)(i + 1), lost);
      last_progress = Clock::now();
    }
    f = quietly([&] { return src.source->read(); });
  }
  const nlohmann::json result = {
      {"frames", frames}, {"ms_per_frame", total_ms / double(frames.size())}, {"lost", lost}};
  if (!out.empty()) {
    std::ofstream((out / "track.json").string()) << result.dump() << "\n";
    plot(out, frames, a.source);
  }
  if (a.json) {
    std::cout << result.dump() << "\n";
    return;
  }
  std::printf("%6s %5s %10s %10s %9s %6s\n", "frame", "found", "x", "y", "angle", "score");
  for (const auto& j : frames) {
    if (j["found"].get<bool>())
      std::printf("%6d %5s %10.3f %10.3f %9.3f %6.1f\n", j["index"].get<int>(), "yes", j["x"].get<double>(),
                  j["y"].get<double>(), j["angle"].get<double>(), j["score"].get<double>());
    else
      std::printf("%6d %5s %10s %10s %9s %6s\n", j["index"].get<int>(), "no", "-", "-", "-", "-");
  }
  std::printf("%zu frames, %d lost, %.3f ms per frame (filters and tracking)%s\n", frames.size(), lost,
              result["ms_per_frame"].get<double>(), out.empty() ? "" : ("; written to " + a.out).c_str());
}

}  // namespace

void add_track_command(CLI::App& app) {
  auto a = std::make_shared<TrackArgs>();
  CLI::App* c = app.add_subcommand("track", "Track one target through a frame source (docs/track.md)");
  c->add_option("--source", a->source,
                "file:PATTERN, video:PATH, device:N or replay:DIR[#CAMERA][@recorded] (docs/record.md)")
      ->required();
  c->add_option("--init", a->init, "The target's box in the first frame: X,Y,W,H (top-left corner and size, px)");
  c->add_option("--part", a->part, "Or a part of the parts database: its model");
  c->add_option("--db", a->db, "Parts database (default: the recording's rig's, else parts.sqlite)");
  c->add_option("--view", a->view,
                "The part's model of this view (name or index); with replay:DIR, the camera to replay");
  c->add_option("--angles", a->angles, "Turns the target may take from its model, MIN:MAX (default -180:180)");
  c->add_option("--pipeline", a->pipeline,
                "Noise-exclusion pipeline for every frame (docs/filter.md; default none, or the recorded camera's)")
      ->each([a](const std::string&) { a->pipeline_given = true; });
  c->add_option("--out", a->out, "Directory for annotated frames (frame_NNNNN.png), track.json and track.png");
  c->add_flag("--json", a->json, "Print {frames: [{index, found, x, y, angle, score}], ms_per_frame, lost}");
  c->callback([a] { run_track(*a); });
}

}  // namespace multiscope::cli
