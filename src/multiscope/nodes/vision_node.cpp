#include "multiscope/nodes/vision_node.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "multiscope/common/error.h"
#include "multiscope/nodes/target_messages.h"

namespace multiscope::nodes {

namespace pb = net::pb;
using namespace std::chrono_literals;

namespace {
double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }
std::chrono::steady_clock::duration period_of(double hz) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / hz));
}
// The requests that change the node: remembered against retries, and recorded.
bool changes_node(const pb::Envelope& e) {
  return e.has_add_target() || e.has_remove_target() || e.has_set_pipeline() || e.has_center_target() ||
         e.has_focus_target() || e.has_assemble_target() || e.has_cancel_task() || e.has_take_over() ||
         e.has_hand_back();
}
nlohmann::json message_json(const google::protobuf::Message& m) {
  std::string text;
  google::protobuf::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  if (!google::protobuf::util::MessageToJsonString(m, &text, o).ok()) return nlohmann::json::object();
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  return j.is_object() ? j : nlohmann::json::object();
}
void to_message(const camera::CameraStatus& c, const std::string& name, pb::CameraStatus* m) {
  m->set_name(name);
  m->set_live(c.live);
  m->set_error(c.error);
  m->set_reopen_error(c.reopen_error);
  m->set_failures(c.failures);
  m->set_reconnects(c.reconnects);
  m->set_down_s(c.down_s);
  m->set_frames(c.stats.delivered);
  m->set_dropped(c.stats.dropped);
  m->set_incomplete(c.stats.incomplete);
}
}  // namespace

VisionNode::VisionNode(VisionNodeOptions options) : options_(std::move(options)), context_(1) {
  if (!(options_.frame_rate_hz > 0 && options_.frame_rate_hz <= 1000))
    throw InputError("vision node: frame rate must be in (0, 1000] Hz");
  for (const auto& c : options_.rig.cameras) views_.push_back(c.geometry);
  high_view_ = options_.rig.reference_camera();
  if (!options_.open_cameras) throw InputError("vision node: no cameras");
  // The sources are read on the loop's thread, which also owns stage_.
  cameras_ = std::make_unique<camera::CameraSet>(options_.open_cameras([this] { return telemetry_stage(); }));
  tracker_ = std::make_unique<track::MultiViewTracker>(views_);
  if (options_.parts_db.empty()) throw InputError("vision node: no parts database file");
  if (!options_.state_dir.empty()) std::filesystem::create_directories(options_.state_dir);
  if (options_.curve || options_.security.authenticate_telemetry)
    zap_ = std::make_unique<net::ZapHandler>(context_, options_.security.authorised_client_keys, options_.log);
  net::RequestServerOptions so;
  so.endpoint = options_.command_endpoint;
  so.curve = options_.curve;
  so.server_keys = options_.security.server_keys;
  if (!options_.state_dir.empty())
    so.reply_journal = (std::filesystem::path(options_.state_dir) / "vision-replies.journal").string();
  // Requests that change the node are remembered; reads (and frames, which are large) are not.
  so.remembered = changes_node;
  so.log = options_.log;
  server_ = std::make_unique<net::RequestServer>(context_, so);
  net::PublisherOptions po;
  po.endpoint = options_.telemetry_endpoint;
  po.source = "vision";
  po.curve = options_.security.authenticate_telemetry;
  po.server_keys = options_.security.server_keys;
  publisher_ = std::make_unique<net::Publisher>(context_, po);
  if (!options_.stage_telemetry.endpoint.empty()) {
    net::SubscriberOptions sub = options_.stage_telemetry;
    sub.topics = {"stage.position"};
    // The simulated world: rendered, and an assembly's truth.
    if (options_.on_world || options_.assembly) sub.topics.push_back("stage.world");
    stage_sub_ = std::make_unique<net::Subscriber>(context_, sub);
  }
  start_ = next_frame_ = Clock::now();
}

VisionNode::~VisionNode() {
  try {
    cancel_task("vision node shut down");
  } catch (const std::exception& e) {
    log(std::string("stopping the task: ") + e.what());
  }
  stage_sub_.reset();
  publisher_.reset();
  server_.reset();
  zap_.reset();
}

void VisionNode::log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

void VisionNode::run(const std::atomic<bool>& stop) {
  const auto period = period_of(options_.frame_rate_hz);
  while (!stop) {
    const auto now = Clock::now();
    if (now >= next_frame_) {
      read_stage_telemetry();
      try {
        process_frame();
      } catch (const InputError& e) {
        log(std::string("frame: ") + e.what());
      } catch (const RuntimeFailure& e) {
        log(std::string("frame: ") + e.what());
      }
      next_frame_ += period;
      if (next_frame_ < now) next_frame_ = now + period;  // fell behind: skip, do not burst
    }
    finish_task_if_done();
    if (options_.recorder && last_task_ && last_task_->SerializeAsString() != recorded_task_) {
      recorded_task_ = last_task_->SerializeAsString();
      with_recorder([&](record::Recorder& r) { r.add_event("task", message_json(*last_task_)); });
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(next_frame_ - Clock::now());
    server_->serve_for(std::clamp(left, 0ms, 5ms), [this](const pb::Envelope& e) { return handle_and_record(e); });
  }
}

pb::Reply VisionNode::handle_and_record(const pb::Envelope& e) {
  pb::Reply r = handle(e);
  if (options_.recorder && changes_node(e)) record_command(e, r);
  return r;
}

pb::Reply VisionNode::answer(const std::string& request_bytes) {
  return server_->respond(request_bytes.data(), request_bytes.size(), "in-process",
                          [this](const pb::Envelope& e) { return handle_and_record(e); });
}

void VisionNode::read_stage_telemetry() {
  if (!stage_sub_) return;
  while (auto m = stage_sub_->receive(0ms)) {
    if (m->message.has_stage_position()) {
      stage_ = m->message.stage_position();
      stage_known_ = true;
      stage_sent_ns_ = m->message.sent_unix_ns();
      if (options_.recorder) with_recorder([&](record::Recorder& r) { r.add_event("stage", message_json(stage_)); });
    }
    if (m->message.has_sim_world()) {
      world_ = m->message.sim_world();
      world_sent_ns_ = m->message.sent_unix_ns();
      if (options_.on_world) options_.on_world(*world_);
    }
  }
}

stage::StagePosition VisionNode::telemetry_stage() const { return {stage_.x_um(), stage_.y_um(), stage_.z_um()}; }

void VisionNode::with_recorder(const std::function<void(record::Recorder&)>& what) {
  if (!options_.recorder) return;
  try {
    what(*options_.recorder);
  } catch (const RuntimeFailure& e) {
    log(std::string("recording stopped: ") + e.what());
    options_.recorder.reset();  // the owner's close() reports it again
  }
}

void VisionNode::record_command(const pb::Envelope& e, const pb::Reply& r) {
  pb::Envelope request = e;
  request.clear_version();
  pb::Reply outcome = r;
  outcome.clear_result();  // the outcome, not the data (frames, target lists)
  with_recorder([&](record::Recorder& rec) {
    rec.add_event("command",
                  {{"id", e.command_id()}, {"request", message_json(request)}, {"reply", message_json(outcome)}});
    if (e.has_set_pipeline() && r.ok()) {
      const int c = e.set_pipeline().camera();
      rec.add_event("pipeline",
                    {{"camera", options_.rig.cameras[size_t(c)].name}, {"pipeline", cameras_->pipeline(c)}});
    }
  });
}

// One line when a camera goes down and when it comes back.
void VisionNode::report_cameras() const {
  for (size_t v = 0; v < latest_.status.size(); ++v) {
    const camera::CameraStatus& c = latest_.status[v];
    if (!c.changed) continue;
    if (!c.live)
      log(c.error + " (down; the other views go on, reopening it)");
    else
      log("camera " + cameras_->name(int(v)) + ": back (reconnect " + std::to_string(c.reconnects) + ")");
  }
}

void VisionNode::process_frame() {
  const auto t0 = Clock::now();
  latest_ = cameras_->capture();
  ++frame_;
  report_cameras();
  const std::int64_t captured_ns = net::unix_time_ns();
  std::optional<uint64_t> plane;  // of the recording: the frames with the stage as the telemetry says
  with_recorder([&](record::Recorder& r) {
    const stage::StagePosition at = telemetry_stage();
    plane =
        r.add_capture(latest_.raw, stage_known_ ? std::optional(cv::Point3d(at.x_um, at.y_um, at.z_um)) : std::nullopt);
  });
  if (task_) {
    // Where the stage was for these frames: the source's own record (the
    // simulator's), or else the telemetry's latest word.
    std::optional<cv::Point3d> seen;
    for (const camera::Frame& r : latest_.raw)
      if (!r.image.empty() && !seen) seen = r.stage_um;
    // The devices' state the frames can show: the older of the stage's position and the simulated world.
    const std::int64_t state_ns = world_ ? std::min(stage_sent_ns_, world_sent_ns_) : stage_sent_ns_;
    task_frames_.publish(latest_.filtered, frame_,
                         seen ? stage::StagePosition{seen->x, seen->y, seen->z} : telemetry_stage(), latest_.raw,
                         state_ns);
  }
  const track::TrackFrame f = tracker_->update(latest_.filtered, seconds(t0 - start_));
  with_recorder([&](record::Recorder& r) { r.add_track(plane, f); });
  publish_frame(f, captured_ns, t0);
  if (stream_) publish_stream();
  if (task_) publish_task_progress();
}

void VisionNode::publish_frame(const track::TrackFrame& f, std::int64_t captured_ns, Clock::time_point t0) {
  pb::Telemetry t;
  pb::VisionFrame* vf = t.mutable_vision_frame();
  vf->set_frame(frame_);
  vf->set_t_s(f.t_s);
  *vf->mutable_stage() = stage_;
  vf->set_stage_known(stage_known_);
  for (const auto& c : options_.rig.cameras) vf->add_view_names(c.name);
  last_states_.clear();
  for (size_t k = 0; k < f.targets.size() && k < targets_.size(); ++k)
    last_states_.push_back(to_message(f.targets[k], targets_[k].id));
  for (const auto& d : f.distances) *vf->add_distances() = to_message(d);
  for (size_t v = 0; v < latest_.status.size(); ++v)
    to_message(latest_.status[v], cameras_->name(int(v)), vf->add_cameras());
  add_sharpness(*vf);  // into last_states_ too
  for (const pb::TargetState& st : last_states_) *vf->add_targets() = st;
  vf->set_captured_unix_ns(captured_ns);
  vf->set_process_ms(seconds(Clock::now() - t0) * 1e3);
  publisher_->publish("vision.frame", std::move(t));
}

void VisionNode::publish_stream() {
  const auto now = Clock::now();
  if (now > stream_->until) {
    stream_.reset();
    return;
  }
  if (now < stream_->next) return;
  pb::Telemetry it;
  *it.mutable_frame_images() = images(stream_->views, stream_->quality, stream_->raw);
  publisher_->publish("vision.images", std::move(it));
  // On the schedule, not from now: a stream at the camera rate sends every frame.
  const auto period = period_of(stream_->max_fps);
  stream_->next += period;
  if (stream_->next + period < now) stream_->next = now;
}

pb::FrameImages VisionNode::images(const std::vector<int>& views, int quality, bool raw) const {
  pb::FrameImages out;
  out.set_frame(frame_);
  std::vector<cv::Mat> frames = latest_.filtered;
  if (raw)
    for (size_t v = 0; v < frames.size(); ++v) frames[v] = latest_.raw[v].image;
  std::vector<int> which = views;
  if (which.empty())
    for (size_t v = 0; v < frames.size(); ++v) which.push_back(int(v));
  for (int v : which) {
    if (v < 0 || size_t(v) >= frames.size()) continue;  // checked when asked
    if (frames[size_t(v)].empty()) {                    // its camera is down: say so, send no picture
      pb::ViewImage* m = out.add_views();
      m->set_view(v);
      m->set_name(options_.rig.cameras[size_t(v)].name);
      m->set_down(true);
      m->set_error(down_reason(v));
      continue;
    }
    std::vector<uchar> jpeg;
    cv::imencode(".jpg", frames[size_t(v)], jpeg, {cv::IMWRITE_JPEG_QUALITY, quality});
    pb::ViewImage* m = out.add_views();
    m->set_view(v);
    m->set_name(options_.rig.cameras[size_t(v)].name);
    m->set_width(frames[size_t(v)].cols);
    m->set_height(frames[size_t(v)].rows);
    m->set_jpeg(jpeg.data(), jpeg.size());
  }
  return out;
}

std::string VisionNode::down_reason(int view) const {
  const camera::CameraStatus& c = latest_.status[size_t(view)];
  std::string why = c.error + " (down for " + std::to_string(int(c.down_s)) + " s";
  if (!c.reopen_error.empty()) why += "; last attempt: " + c.reopen_error;
  return why + ")";
}

}  // namespace multiscope::nodes
