// multiscope camera list|info|grab: the cameras attached, what a source
// delivers, and frames grabbed from it to PNG files. Every source URI works
// (file:, video:, device:, aravis:).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "multiscope/camera/camera_list.h"
#include "multiscope/camera/frame_source.h"
#include "multiscope/common/error.h"
#include "output_dir.h"
#include "progress.h"

namespace multiscope::cli {

namespace {

struct CameraArgs {
  std::string source, out;
  int frames = 10;
  bool json = false;
};

nlohmann::json range_json(const std::optional<std::pair<double, double>>& r) {
  return r ? nlohmann::json{r->first, r->second} : nlohmann::json();
}

void run_list(const CameraArgs& a) {
  const std::vector<camera::CameraDevice> cams = camera::list_cameras();
  if (a.json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& d : cams)
      j.push_back({{"source", d.source},
                   {"kind", d.kind},
                   {"id", d.id},
                   {"vendor", d.vendor},
                   {"model", d.model},
                   {"serial", d.serial},
                   {"address", d.address},
                   {"protocol", d.protocol}});
    std::cout << j.dump() << "\n";
    return;
  }
  if (cams.empty()) std::printf("no cameras found (GenICam through Aravis, V4L2)\n");
  for (const auto& d : cams)
    std::printf("%-32s %s %s%s%s  %s %s\n", d.source.c_str(), d.vendor.c_str(), d.model.c_str(),
                d.serial.empty() ? "" : "  serial ", d.serial.c_str(), d.protocol.c_str(), d.address.c_str());
}

void run_info(const CameraArgs& a) {
  std::unique_ptr<camera::FrameSource> src = camera::open_source(a.source);
  camera::SourceInfo i = src->info();
  // Files and videos know their size only from a frame.
  if (i.size_px.area() == 0)
    if (const auto f = src->read()) i.size_px = f->image.size();
  if (a.json) {
    std::cout << nlohmann::json{{"source", src->describe()},
                                {"kind", i.kind},
                                {"id", i.id},
                                {"model", i.model},
                                {"size_px", {i.size_px.width, i.size_px.height}},
                                {"pixel_format", i.pixel_format},
                                {"frame_rate_hz", i.frame_rate_hz},
                                {"exposure_us", i.exposure_us ? nlohmann::json(*i.exposure_us) : nlohmann::json()},
                                {"exposure_us_range", range_json(i.exposure_us_range)},
                                {"gain", i.gain ? nlohmann::json(*i.gain) : nlohmann::json()},
                                {"gain_range", range_json(i.gain_range)}}
                     .dump()
              << "\n";
    return;
  }
  std::printf("%s\n  kind %s, id %s%s%s\n  size %d x %d px, pixel format %s, frame rate %.3g Hz\n",
              src->describe().c_str(), i.kind.c_str(), i.id.c_str(), i.model.empty() ? "" : ", model ", i.model.c_str(),
              i.size_px.width, i.size_px.height, i.pixel_format.empty() ? "?" : i.pixel_format.c_str(),
              i.frame_rate_hz);
  if (i.exposure_us)
    std::printf("  exposure %g us (%g .. %g)\n", *i.exposure_us, i.exposure_us_range->first,
                i.exposure_us_range->second);
  if (i.gain) std::printf("  gain %g (%g .. %g)\n", *i.gain, i.gain_range->first, i.gain_range->second);
}

void run_grab(const CameraArgs& a) {
  if (a.frames < 1) throw InputError("--frames " + std::to_string(a.frames) + ": must be at least 1");
  std::unique_ptr<camera::FrameSource> src = camera::open_source(a.source);
  const std::filesystem::path dir = make_output_dir(a.out);
  const auto progress = progress_printer("grab");
  int n = 0;
  double t_first = 0, t_last = 0;
  cv::Size size;
  for (; n < a.frames; ++n) {
    const std::optional<camera::Frame> f = src->read();
    if (!f) break;
    if (n == 0) t_first = f->timestamp_s;
    t_last = f->timestamp_s;
    size = f->image.size();
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04d.png", n);
    const std::string path = (dir / name).string();
    if (!cv::imwrite(path, f->image)) throw RuntimeFailure(path + ": cannot write the frame");
    if (progress) progress(n + 1, a.frames);
  }
  if (n == 0) throw InputError(a.source + ": the source has no frames");
  if (n < a.frames) std::fprintf(stderr, "grab: the source ended after %d of %d frames\n", n, a.frames);
  // The rate the frames were taken at, by the source's own clock (a camera's).
  const double fps = n > 1 && t_last > t_first ? (n - 1) / (t_last - t_first) : 0.0;
  const camera::SourceStats s = src->stats();
  if (a.json) {
    std::cout << nlohmann::json{{"source", src->describe()},
                                {"frames", n},
                                {"fps", fps},
                                {"dropped", s.dropped},
                                {"incomplete", s.incomplete},
                                {"size_px", {size.width, size.height}},
                                {"out", dir.string()}}
                     .dump()
              << "\n";
    return;
  }
  std::printf("%d frames of %d x %d px from %s to %s: %.2f fps, %llu dropped, %llu incomplete\n", n, size.width,
              size.height, src->describe().c_str(), dir.string().c_str(), fps,
              static_cast<unsigned long long>(s.dropped), static_cast<unsigned long long>(s.incomplete));
}

}  // namespace

void add_camera_command(CLI::App& app) {
  auto a = std::make_shared<CameraArgs>();
  CLI::App* c = app.add_subcommand("camera", "Cameras attached, a source's properties, frames grabbed to PNG");
  c->require_subcommand(1);
  CLI::App* list =
      c->add_subcommand("list", "GenICam cameras (Aravis) and V4L2 devices, with the source that opens each");
  list->add_flag("--json", a->json, "Print one JSON array");
  list->callback([a] { run_list(*a); });
  const std::string uri = "file:PATTERN, video:PATH, device:N or aravis:DEVICE_ID[?options] (docs/camera.md)";
  CLI::App* info = c->add_subcommand("info", "Size, pixel format, frame rate, exposure and gain of a source");
  info->add_option("--source", a->source, uri)->required();
  info->add_flag("--json", a->json, "Print one JSON object");
  info->callback([a] { run_info(*a); });
  CLI::App* grab = c->add_subcommand("grab", "Write N frames of a source to DIR/frame_0000.png ...");
  grab->add_option("--source", a->source, uri)->required();
  grab->add_option("--frames", a->frames, "Frames to grab (default 10)");
  grab->add_option("--out", a->out, "Directory for the PNG files (created when missing)")->required();
  grab->add_flag("--json", a->json, "Print one JSON object: source, frames, fps, dropped, incomplete, size_px");
  grab->callback([a] { run_grab(*a); });
}

}  // namespace multiscope::cli
