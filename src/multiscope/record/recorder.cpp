#include "multiscope/record/recorder.h"

#include <ctime>
#include <filesystem>
#include <fstream>

#include "multiscope/common/error.h"
#include "multiscope/record/track_json.h"

namespace multiscope::record {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kFlushEvery = std::chrono::milliseconds(500);

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

void check_dir(const RecorderOptions& o) {
  if (o.dir.empty()) throw InputError("recording: no directory");
  if (o.cameras.empty()) throw InputError("recording " + o.dir + ": no cameras");
  for (size_t i = 0; i < o.cameras.size(); ++i) {
    const std::string& n = o.cameras[i].name;
    if (n.empty() || n == "." || n == ".." || n.find('/') != std::string::npos || n.find('#') != std::string::npos)
      throw InputError("recording " + o.dir + ": camera name '" + n + "' cannot name a file");
    for (size_t j = 0; j < i; ++j)
      if (o.cameras[j].name == n) throw InputError("recording " + o.dir + ": two cameras named " + n);
  }
  std::error_code ec;
  fs::create_directories(o.dir, ec);
  if (!fs::is_directory(o.dir, ec)) throw InputError("recording " + o.dir + ": cannot create the directory");
  for (const auto& e : fs::directory_iterator(o.dir, ec)) {
    const std::string f = e.path().filename().string();
    if (f == "events.jsonl" || f == "rig.json" || (f.size() > 8 && f.substr(f.size() - 8) == ".ome.tif"))
      throw InputError("recording " + o.dir + ": the directory already holds a recording (" + f + ")");
  }
}

}  // namespace

Recorder::Recorder(RecorderOptions options) : opt_(std::move(options)) {
  check_dir(opt_);
  start_ = Clock::now();
  if (!opt_.rig_json.empty()) {
    const std::string path = (fs::path(opt_.dir) / "rig.json").string();
    std::ofstream f(path, std::ios::binary);
    f << opt_.rig_json;
    f.close();
    if (!f) throw RuntimeFailure(path + ": cannot write the rig");
    rig_bytes_ = opt_.rig_json.size();
  }
  for (const RecordedCamera& c : opt_.cameras) {
    OmeTiffWriterOptions w;
    w.path = (fs::path(opt_.dir) / (c.name + ".ome.tif")).string();
    w.image_name = c.name;
    w.size_px = c.size_px;
    w.physical_size_x_um = c.um_per_px_x;
    w.physical_size_y_um = c.um_per_px_y;
    w.bigtiff_threshold_bytes = opt_.bigtiff_threshold_bytes;
    writers_.push_back(std::make_unique<OmeTiffWriter>(w));
    stats_.cameras.push_back({c.name, w.path, 0, 0, false});
  }
  events_ = std::make_unique<EventLog>((fs::path(opt_.dir) / "events.jsonl").string());
  json names = json::array();
  for (const RecordedCamera& c : opt_.cameras) names.push_back(c.name);
  add_event("start", {{"utc", utc_now()}, {"cameras", names}});
  thread_ = std::thread([this] { run(); });
}

Recorder::~Recorder() {
  try {
    close();
  } catch (const std::exception&) {
    // close() reports it to an owner who calls it.
  }
}

double Recorder::now_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

std::optional<uint64_t> Recorder::add_capture(const std::vector<camera::Frame>& frames,
                                              std::optional<cv::Point3d> stage_um) {
  if (frames.size() != opt_.cameras.size())
    throw InputError("recording " + opt_.dir + ": " + std::to_string(frames.size()) + " frames for " +
                     std::to_string(opt_.cameras.size()) + " cameras");
  size_t bytes = 0;
  json missing = json::array();
  for (size_t c = 0; c < frames.size(); ++c) {
    const cv::Mat& m = frames[c].image;
    if (m.empty()) {  // its camera is down: a black page keeps the planes aligned, the event says so
      missing.push_back(opt_.cameras[c].name);
      continue;
    }
    if (m.type() != CV_8UC1 || m.size() != opt_.cameras[c].size_px)
      throw InputError("recording " + opt_.dir + ": camera " + opt_.cameras[c].name + " gave a " +
                       std::to_string(m.cols) + "x" + std::to_string(m.rows) + " frame that is not its 8-bit " +
                       std::to_string(opt_.cameras[c].size_px.width) + "x" +
                       std::to_string(opt_.cameras[c].size_px.height));
    bytes += m.total();
  }
  const double t = now_s();
  std::lock_guard<std::mutex> lk(mu_);
  if (!stats_.failure.empty()) throw RuntimeFailure(stats_.failure);
  if (closing_) throw RuntimeFailure("recording " + opt_.dir + ": already closed");
  const uint64_t capture = stats_.captures++;
  if (queued_bytes_ > 0 && queued_bytes_ + bytes > opt_.queue_bytes) {
    ++stats_.captures_dropped;
    Item e;
    e.type = "dropped";
    e.t_s = t;
    e.event = {{"capture", capture}, {"queued_bytes", queued_bytes_}};
    queue_.push_back(std::move(e));
    ++queued_events_;
    cv_.notify_one();
    return std::nullopt;
  }
  Item it;
  it.frames = frames;
  for (camera::Frame& f : it.frames)
    if (!f.stage_um && stage_um) f.stage_um = stage_um;
  it.bytes = bytes;
  queue_.push_back(std::move(it));
  queued_bytes_ += bytes;
  stats_.queue_peak_bytes = std::max(stats_.queue_peak_bytes, queued_bytes_);
  if (!missing.empty()) {
    Item e;
    e.type = "missing";
    e.t_s = t;
    e.event = {{"plane", planes_}, {"cameras", std::move(missing)}};
    queue_.push_back(std::move(e));
    ++queued_events_;
  }
  cv_.notify_one();
  return planes_++;
}

void Recorder::add_event(const std::string& type, json fields) {
  if (!fields.is_object()) throw InputError("recording: an event's fields must be a JSON object");
  const double t = now_s();
  std::lock_guard<std::mutex> lk(mu_);
  if (!stats_.failure.empty()) throw RuntimeFailure(stats_.failure);
  if (closing_) throw RuntimeFailure("recording " + opt_.dir + ": already closed");
  if (queued_events_ >= opt_.queue_events) {
    ++stats_.events_dropped;
    return;
  }
  Item it;
  it.type = type;
  it.t_s = t;
  it.event = std::move(fields);
  queue_.push_back(std::move(it));
  ++queued_events_;
  cv_.notify_one();
}

void Recorder::add_track(std::optional<uint64_t> plane, const track::TrackFrame& frame) {
  json j = track_frame_json(frame);
  j["plane"] = plane ? json(*plane) : json(nullptr);
  add_event("track", std::move(j));
}

void Recorder::write(Item& it) {
  if (it.frames.empty()) {
    std::string line = "{\"type\":" + json(it.type).dump() + ",\"t_s\":" + json(it.t_s).dump();
    const std::string rest = it.event.dump();
    if (rest.size() > 2) line += "," + rest.substr(1, rest.size() - 2);
    events_->append(line + "}");
    return;
  }
  for (size_t c = 0; c < it.frames.size(); ++c) {
    const camera::Frame& f = it.frames[c];
    if (f.image.empty())  // a camera that was down: no time, no position, no pixels
      writers_[c]->write(cv::Mat::zeros(opt_.cameras[c].size_px, CV_8UC1), {});
    else
      writers_[c]->write(f.image, {f.timestamp_s, f.stage_um, f.exposure_s});
  }
}

void Recorder::run() {
  auto last_flush = Clock::now();
  for (;;) {
    std::unique_lock<std::mutex> lk(mu_);
    cv_.wait_for(lk, kFlushEvery, [&] { return !queue_.empty() || closing_; });
    if (queue_.empty() && closing_) break;
    std::optional<Item> it;
    if (!queue_.empty()) {
      it = std::move(queue_.front());
      queue_.pop_front();
    }
    lk.unlock();
    try {
      if (it) write(*it);
      if (Clock::now() - last_flush >= kFlushEvery) {
        events_->flush();
        last_flush = Clock::now();
      }
    } catch (const std::exception& e) {
      return fail(e.what());
    }
    lk.lock();
    if (it) {
      queued_bytes_ -= it->bytes;
      if (it->frames.empty()) --queued_events_;
    }
    for (size_t c = 0; c < writers_.size(); ++c) {
      stats_.cameras[c].frames = writers_[c]->planes();
      stats_.cameras[c].bytes = writers_[c]->bytes();
      stats_.cameras[c].bigtiff = writers_[c]->bigtiff();
    }
    stats_.events = events_->lines();
    event_bytes_ = events_->bytes();
  }
  close_files();
}

void Recorder::close_files() {
  try {
    RecorderStats s = stats();
    events_->append("{\"type\":\"end\",\"t_s\":" + json(now_s()).dump() + ",\"captures\":" +
                    std::to_string(s.captures) + ",\"captures_dropped\":" + std::to_string(s.captures_dropped) +
                    ",\"events_dropped\":" + std::to_string(s.events_dropped) + "}");
    for (auto& w : writers_) w->close();
    events_->close();
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  std::lock_guard<std::mutex> lk(mu_);
  for (size_t c = 0; c < writers_.size(); ++c) stats_.cameras[c].bytes = writers_[c]->bytes();
  stats_.events = events_->lines();
  event_bytes_ = events_->bytes();
}

void Recorder::fail(const std::string& why) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stats_.failure = "recording " + opt_.dir + ": " + why;
    queue_.clear();
    queued_bytes_ = queued_events_ = 0;
  }
  // Close what is still open with what it holds: its metadata needs no new space.
  for (auto& w : writers_) {
    try {
      w->close();
    } catch (const std::exception&) {
      // The first failure is the one reported.
    }
  }
  try {
    events_->append("{\"type\":\"failure\",\"t_s\":" + json(now_s()).dump() + ",\"reason\":" + json(why).dump() + "}");
    events_->close();
  } catch (const std::exception&) {
    // Likewise: the log keeps its last whole line.
  }
  std::lock_guard<std::mutex> lk(mu_);
  for (size_t c = 0; c < writers_.size(); ++c) {
    stats_.cameras[c].frames = writers_[c]->planes();
    stats_.cameras[c].bytes = writers_[c]->bytes();
  }
  stats_.events = events_->lines();
  event_bytes_ = events_->bytes();
}

RecorderStats Recorder::stats() const {
  std::lock_guard<std::mutex> lk(mu_);
  RecorderStats s = stats_;
  s.seconds = now_s();
  s.bytes = rig_bytes_;
  for (const auto& c : s.cameras) s.bytes += c.bytes;
  s.bytes += event_bytes_;
  return s;
}

RecorderStats Recorder::close() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    if (closed_) return stats_;
    closing_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  RecorderStats s = stats();
  {
    std::lock_guard<std::mutex> lk(mu_);
    closed_ = true;
  }
  if (!s.failure.empty()) throw RuntimeFailure(s.failure);
  return s;
}

}  // namespace multiscope::record
