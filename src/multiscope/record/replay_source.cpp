#include "multiscope/record/replay_source.h"

#include <algorithm>
#include <filesystem>
#include <thread>

#include "multiscope/common/error.h"

namespace multiscope::record {

namespace fs = std::filesystem;

namespace {
const std::string kPrefix = "replay:";
const std::string kSuffix = ".ome.tif";

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? "none" : s;
}
}  // namespace

bool is_replay_uri(const std::string& uri) { return uri.rfind(kPrefix, 0) == 0; }

ReplayUri parse_replay_uri(const std::string& uri) {
  if (!is_replay_uri(uri)) throw InputError(uri + ": not a replay source (replay:DIR[#CAMERA][@recorded])");
  std::string rest = uri.substr(kPrefix.size());
  ReplayUri u;
  const size_t at = rest.rfind('@');
  if (at != std::string::npos && rest.find('/', at) == std::string::npos && rest.find('#', at) == std::string::npos) {
    const std::string speed = rest.substr(at + 1);
    if (speed == "recorded")
      u.speed = ReplaySpeed::recorded;
    else if (speed != "fast")
      throw InputError(uri + ": the replay speed must be @fast or @recorded, not @" + speed);
    rest.resize(at);
  }
  const size_t hash = rest.rfind('#');
  if (hash != std::string::npos) {
    u.camera = rest.substr(hash + 1);
    rest.resize(hash);
    if (u.camera.empty()) throw InputError(uri + ": no camera name after #");
  }
  if (rest.empty()) throw InputError(uri + ": no recording directory (replay:DIR[#CAMERA])");
  u.dir = rest;
  return u;
}

std::string replay_uri(const ReplayUri& u) {
  return kPrefix + u.dir + (u.camera.empty() ? "" : "#" + u.camera) +
         (u.speed == ReplaySpeed::recorded ? "@recorded" : "");
}

std::vector<std::string> recorded_cameras(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError("replay:" + dir + ": no such recording directory");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string f = e.path().filename().string();
    if (f.size() > kSuffix.size() && f.compare(f.size() - kSuffix.size(), kSuffix.size(), kSuffix) == 0)
      names.push_back(f.substr(0, f.size() - kSuffix.size()));
  }
  std::sort(names.begin(), names.end());
  return names;
}

ReplaySource::ReplaySource(const std::string& dir, const std::string& camera, ReplaySpeed speed)
    : dir_(dir), camera_(camera), speed_(speed) {
  const std::vector<std::string> cams = recorded_cameras(dir);
  if (std::find(cams.begin(), cams.end(), camera) == cams.end())
    throw InputError("replay:" + dir + ": no camera " + camera + " in the recording (it has " + join(cams) + ")");
  reader_ = std::make_unique<OmeTiffReader>((fs::path(dir) / (camera + kSuffix)).string());
  if (reader_->pages() == 0) throw InputError(describe() + ": the recording has no frames");
}

std::string ReplaySource::describe() const { return replay_uri({dir_, camera_, speed_}); }

camera::SourceInfo ReplaySource::info() const {
  camera::SourceInfo i;
  i.kind = "replay";
  i.id = dir_ + "#" + camera_;
  i.size_px = reader_->metadata().size_px;
  i.pixel_format = "Mono8";
  const auto& p = reader_->metadata().planes;
  if (p.size() > 1 && p.back().delta_t_s > p.front().delta_t_s)
    i.frame_rate_hz = double(p.size() - 1) / (p.back().delta_t_s - p.front().delta_t_s);
  return i;
}

std::optional<camera::Frame> ReplaySource::read() {
  std::optional<cv::Mat> img = reader_->next();
  if (!img) return std::nullopt;
  camera::Frame f;
  f.image = std::move(*img);
  f.sequence = next_;
  const auto& planes = reader_->metadata().planes;
  if (next_ < planes.size()) {
    const OmePlane& p = planes[size_t(next_)];
    f.timestamp_s = p.delta_t_s;
    f.stage_um = p.position_um;
    f.exposure_s = p.exposure_s;
  } else {
    f.timestamp_s = double(next_) / 30.0;  // a file never closed has no times: the station's usual rate
  }
  if (speed_ == ReplaySpeed::recorded) {
    const auto now = std::chrono::steady_clock::now();
    if (next_ == 0) {
      started_ = now;
      first_t_s_ = f.timestamp_s;
    } else {
      std::this_thread::sleep_until(started_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                   std::chrono::duration<double>(f.timestamp_s - first_t_s_)));
    }
  }
  ++next_;
  return f;
}

std::unique_ptr<camera::FrameSource> open_replay(const std::string& uri, const std::string& default_camera) {
  ReplayUri u = parse_replay_uri(uri);
  if (u.camera.empty()) u.camera = default_camera;
  if (u.camera.empty()) {
    const std::vector<std::string> cams = recorded_cameras(u.dir);
    if (cams.size() != 1)
      throw InputError(uri + ": the recording has " + std::to_string(cams.size()) + " cameras (" + join(cams) +
                       "): name one, replay:" + u.dir + "#CAMERA");
    u.camera = cams[0];
  }
  return std::make_unique<ReplaySource>(u.dir, u.camera, u.speed);
}

}  // namespace multiscope::record
