#include "multiscope/nodes/vision_node.h"

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "multiscope/common/error.h"
#include "multiscope/control/selective_fov.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/nodes/remote_stage.h"

namespace multiscope::nodes {

namespace pb = net::pb;
using namespace std::chrono_literals;

namespace {
// Thrown inside the task thread's capture/wait when the task is to stop.
struct TaskCancelled {};

double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }

pb::TargetState to_message(const track::TargetState& s, int id) {
  pb::TargetState m;
  m.set_id(id);
  m.set_name(s.name);
  m.set_tracked(s.tracked);
  m.set_lost_frames(s.lost_frames);
  m.set_x_um(s.um.x);
  m.set_y_um(s.um.y);
  m.set_vx_um_s(s.velocity_um_s.x);
  m.set_vy_um_s(s.velocity_um_s.y);
  m.set_angle_deg(s.angle_deg);
  m.set_length_um(s.size_um.width);
  m.set_width_um(s.size_um.height);
  for (size_t v = 0; v < s.views.size(); ++v) {
    const track::ViewObservation& o = s.views[v];
    pb::ViewObservation* w = m.add_views();
    w->set_expected(o.expected);
    w->set_found(o.found);
    w->set_used(o.used);
    w->set_x_px(o.px.x);
    w->set_y_px(o.px.y);
    w->set_angle_deg(o.angle_deg);
    w->set_score(o.score);
    if (v < s.px.size()) w->set_fused_x_px(s.px[v].x), w->set_fused_y_px(s.px[v].y);
  }
  return m;
}

pb::Reply reply_with_task(const std::string& id, const pb::TaskStatus& t) {
  pb::Reply r = net::ok_reply(id);
  *r.mutable_task() = t;
  return r;
}
}  // namespace

struct VisionNode::Task {
  std::string id;
  pb::CenterTarget request;
  std::string part;
  int target_id = 0;
  Clock::time_point started;
  std::atomic<bool> cancel{false};
  std::atomic<bool> done{false};
  std::atomic<int> frames{0};
  std::mutex mu;  // cancel_reason and result
  std::string cancel_reason;
  pb::TaskStatus result;
  std::thread thread;
};

VisionNode::VisionNode(VisionNodeOptions options) : options_(std::move(options)), context_(1) {
  if (!(options_.frame_rate_hz > 0 && options_.frame_rate_hz <= 1000))
    throw InputError("vision node: frame rate must be in (0, 1000] Hz");
  for (const auto& c : options_.rig.cameras) views_.push_back(c.geometry);
  high_view_ = options_.rig.reference_camera();
  if (!options_.open_cameras) throw InputError("vision node: no cameras");
  // The loop's own thread reads the stage position: the sources are read there.
  cameras_ = std::make_unique<camera::CameraSet>(options_.open_cameras([this] {
    return stage::StagePosition{stage_.x_um(), stage_.y_um(), stage_.z_um()};
  }));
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
  so.remembered = [](const pb::Envelope& e) {
    return e.has_add_target() || e.has_remove_target() || e.has_set_pipeline() || e.has_center_target() ||
           e.has_cancel_task() || e.has_take_over() || e.has_hand_back();
  };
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
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / options_.frame_rate_hz));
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
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(next_frame_ - Clock::now());
    server_->serve_for(std::clamp(left, 0ms, 5ms), [this](const pb::Envelope& e) { return handle(e); });
  }
}

void VisionNode::read_stage_telemetry() {
  if (!stage_sub_) return;
  while (auto m = stage_sub_->receive(0ms)) {
    if (m->message.has_stage_position()) {
      stage_ = m->message.stage_position();
      stage_known_ = true;
    }
  }
}

void VisionNode::process_frame() {
  const auto t0 = Clock::now();
  latest_ = cameras_->capture();
  ++frame_;
  const std::int64_t captured_ns = net::unix_time_ns();
  // Where the stage was for these frames: the source's own record (the
  // simulator's), or else the telemetry's latest word.
  const std::optional<cv::Point3d>& seen = latest_.raw[0].stage_um;
  const stage::StagePosition frame_stage = seen ? stage::StagePosition{seen->x, seen->y, seen->z}
                                                : stage::StagePosition{stage_.x_um(), stage_.y_um(), stage_.z_um()};
  if (task_) {
    auto copy = std::make_shared<std::vector<cv::Mat>>();
    for (const cv::Mat& m : latest_.filtered) copy->push_back(m.clone());
    {
      std::lock_guard<std::mutex> lock(frames_mu_);
      task_frames_ = std::move(copy);
      task_frame_ = frame_;
      task_frame_stage_ = frame_stage;
    }
    frames_cv_.notify_all();
  }
  const track::TrackFrame f = tracker_->update(latest_.filtered, seconds(t0 - start_));
  pb::Telemetry t;
  pb::VisionFrame* vf = t.mutable_vision_frame();
  vf->set_frame(frame_);
  vf->set_t_s(f.t_s);
  *vf->mutable_stage() = stage_;
  vf->set_stage_known(stage_known_);
  for (const auto& c : options_.rig.cameras) vf->add_view_names(c.name);
  last_states_.clear();
  for (size_t k = 0; k < f.targets.size() && k < targets_.size(); ++k) {
    last_states_.push_back(to_message(f.targets[k], targets_[k].id));
    *vf->add_targets() = last_states_.back();
  }
  for (const auto& d : f.distances) {
    pb::TargetDistance* m = vf->add_distances();
    m->set_a(d.a);
    m->set_b(d.b);
    m->set_um(d.um);
    for (double px : d.px) m->add_px(px);
  }
  vf->set_captured_unix_ns(captured_ns);
  vf->set_process_ms(seconds(Clock::now() - t0) * 1e3);
  publisher_->publish("vision.frame", std::move(t));

  if (stream_) {
    const auto now = Clock::now();
    if (now > stream_->until) {
      stream_.reset();
    } else if (now >= stream_->next) {
      pb::Telemetry it;
      *it.mutable_frame_images() = images(stream_->views, stream_->quality, stream_->raw);
      publisher_->publish("vision.images", std::move(it));
      // On the schedule, not from now: a stream at the camera rate sends every frame.
      const auto period =
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / stream_->max_fps));
      stream_->next += period;
      if (stream_->next + period < now) stream_->next = now;
    }
  }
  if (task_) publish_task_progress();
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

pb::TargetList VisionNode::target_list() const {
  pb::TargetList l;
  for (size_t k = 0; k < targets_.size(); ++k) {
    if (k < last_states_.size()) {
      *l.add_targets() = last_states_[k];
    } else {  // added since the last frame
      pb::TargetState* s = l.add_targets();
      s->set_id(targets_[k].id);
      s->set_name(targets_[k].model.name);
    }
  }
  return l;
}

track::TargetModel VisionNode::model_of_part(const std::string& part) const {
  const db::PartsDb parts = db::PartsDb::open(options_.parts_db, db::PartsDb::Access::read_only);
  const std::optional<db::Part> p = parts.find(part);
  if (!p) throw InputError("part '" + part + "' is not in the parts database " + options_.parts_db);
  return db::to_target_model(*p, views_);
}

int VisionNode::add_tracked(track::TargetModel model, std::optional<cv::Point2d> near_um, double radius_um) {
  Target t;
  t.id = next_target_id_++;
  t.near_um = near_um;
  t.near_radius_um = radius_um;
  if (near_um)
    tracker_->add_target_near(model, *near_um, radius_um);
  else
    tracker_->add_target(model);
  t.model = std::move(model);
  targets_.push_back(std::move(t));
  return targets_.back().id;
}

void VisionNode::rebuild_tracker() {
  // The tracker cannot forget a target; a new one starts the others where they were.
  auto fresh = std::make_unique<track::MultiViewTracker>(views_);
  std::vector<pb::TargetState> states;
  for (const Target& t : targets_) {
    const auto it = std::find_if(last_states_.begin(), last_states_.end(),
                                 [&](const pb::TargetState& s) { return s.id() == t.id; });
    if (it != last_states_.end() && it->tracked()) {
      fresh->add_target(t.model, cv::Point2d(it->x_um(), it->y_um()), it->angle_deg());
      states.push_back(*it);
    } else {
      if (t.near_um)
        fresh->add_target_near(t.model, *t.near_um, t.near_radius_um);
      else
        fresh->add_target(t.model);
      pb::TargetState s;
      s.set_id(t.id);
      s.set_name(t.model.name);
      states.push_back(s);
    }
  }
  tracker_ = std::move(fresh);
  last_states_ = std::move(states);
}

pb::Reply VisionNode::add_target(const pb::Envelope& e) {
  const pb::AddTarget& a = e.add_target();
  if (a.part().empty()) return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "add_target.part: empty");
  if (a.near() && !(a.radius_um() > 0))
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "add_target.radius_um: must be positive with near");
  track::TargetModel model;
  try {
    model = model_of_part(a.part());
  } catch (const InputError& err) {
    return net::error_reply(e.command_id(), pb::UNKNOWN_PART, err.what());
  }
  const int id = add_tracked(
      std::move(model), a.near() ? std::optional<cv::Point2d>(cv::Point2d(a.near_x_um(), a.near_y_um())) : std::nullopt,
      a.radius_um());
  log("target " + std::to_string(id) + ": part " + a.part() + " (from client '" + e.client() + "')");
  pb::Reply r = net::ok_reply(e.command_id());
  *r.mutable_targets() = target_list();
  r.mutable_targets()->set_added_id(id);
  return r;
}

pb::Reply VisionNode::remove_target(const pb::Envelope& e) {
  const int id = e.remove_target().target_id();
  const auto it = std::find_if(targets_.begin(), targets_.end(), [&](const Target& t) { return t.id == id; });
  if (it == targets_.end())
    return net::error_reply(e.command_id(), pb::UNKNOWN_TARGET,
                            "remove_target.target_id: no target " + std::to_string(id));
  if (task_ && task_->target_id == id)
    return net::error_reply(e.command_id(), pb::BUSY,
                            "target " + std::to_string(id) + " is being centred (cancel the task first)");
  targets_.erase(it);
  rebuild_tracker();
  pb::Reply r = net::ok_reply(e.command_id());
  *r.mutable_targets() = target_list();
  return r;
}

pb::Reply VisionNode::get_frames(const pb::Envelope& e) {
  const pb::GetFrames& g = e.get_frames();
  const int q = g.jpeg_quality() == 0 ? 80 : g.jpeg_quality();
  if (q < 1 || q > 100)
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "get_frames.jpeg_quality: must be 1-100");
  for (int v : g.views())
    if (v < 0 || size_t(v) >= cameras_->count())
      return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "get_frames.views: no view " + std::to_string(v));
  pb::Reply r = net::ok_reply(e.command_id());
  if (frame_ == 0 || frame_ <= g.after_frame()) {
    r.mutable_images()->set_frame(frame_);  // nothing newer yet: ask again
    return r;
  }
  *r.mutable_images() = images({g.views().begin(), g.views().end()}, q, g.raw());
  return r;
}

pb::Reply VisionNode::set_pipeline(const pb::Envelope& e) {
  const pb::SetPipeline& s = e.set_pipeline();
  try {
    cameras_->set_pipeline(s.camera(), s.pipeline());
  } catch (const InputError& err) {
    log(std::string("set_pipeline refused: ") + err.what());
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, std::string("set_pipeline: ") + err.what());
  }
  log("camera " + options_.rig.cameras[size_t(s.camera())].name + ": pipeline '" + cameras_->pipeline(s.camera()) +
      "' (from client '" + e.client() + "')");
  return net::ok_reply(e.command_id());
}

pb::Reply VisionNode::center_target(const pb::Envelope& e) {
  const pb::CenterTarget& c = e.center_target();
  if (operator_in_control_)
    return net::error_reply(e.command_id(), pb::BUSY, "the operator has the stage (until the operator hands back)");
  if (task_) return net::error_reply(e.command_id(), pb::BUSY, "task " + task_->id + " is running");
  if (c.tolerance_px() < 0 || c.timeout_s() < 0 || c.speed_um_s() < 0)
    return net::error_reply(e.command_id(), pb::BAD_ARGUMENT,
                            "center_target: tolerance_px, timeout_s and speed_um_s must not be negative");
  int id = -1;
  if (c.by_id()) {
    id = c.target_id();
    if (std::none_of(targets_.begin(), targets_.end(), [&](const Target& t) { return t.id == id; }))
      return net::error_reply(e.command_id(), pb::UNKNOWN_TARGET,
                              "center_target.target_id: no target " + std::to_string(id));
  } else {
    if (c.part().empty()) return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "center_target.part: empty");
    for (const Target& t : targets_)
      if (t.model.name == c.part()) {
        id = t.id;
        break;
      }
    if (id < 0) {
      try {
        id = add_tracked(model_of_part(c.part()), std::nullopt, 0);
      } catch (const InputError& err) {
        return net::error_reply(e.command_id(), pb::UNKNOWN_PART, err.what());
      }
    }
  }
  start_task(e.command_id(), c, id);
  log("task " + e.command_id() + ": centring target " + std::to_string(id) + " (" + task_->part + ") for client '" +
      e.client() + "'");
  pb::TaskStatus s;
  s.set_task_id(task_->id);
  s.set_state(pb::TASK_RUNNING);
  s.set_part(task_->part);
  s.set_target_id(id);
  return reply_with_task(e.command_id(), s);
}

void VisionNode::start_task(const std::string& task_id, const pb::CenterTarget& request, int target_id) {
  const auto it = std::find_if(targets_.begin(), targets_.end(), [&](const Target& t) { return t.id == target_id; });
  auto task = std::make_unique<Task>();
  task->id = task_id;
  task->request = request;
  task->part = it->model.name;
  task->target_id = target_id;
  task->started = Clock::now();
  // The task's own tracker starts where the loop's sees the part, or acquires it.
  auto tracker = std::make_shared<track::MultiViewTracker>(views_);
  const size_t k = size_t(it - targets_.begin());
  if (k < last_states_.size() && last_states_[k].tracked())
    tracker->add_target(it->model, cv::Point2d(last_states_[k].x_um(), last_states_[k].y_um()),
                        last_states_[k].angle_deg());
  else if (it->near_um)
    tracker->add_target_near(it->model, *it->near_um, it->near_radius_um);
  else
    tracker->add_target(it->model);
  control::ServoOptions so;
  so.tolerance_px = request.tolerance_px() > 0 ? request.tolerance_px() : 0.5;
  so.timeout_s = request.timeout_s() > 0 ? request.timeout_s() : 60;
  so.speed_um_s = request.speed_um_s() > 0 ? request.speed_um_s() : options_.rig.stage.max_speed_um_s;
  so.frame_interval_s = 1.0 / options_.frame_rate_hz;
  Task* t = task.get();
  {
    std::lock_guard<std::mutex> lock(frames_mu_);
    task_frames_.reset();
  }
  t->thread = std::thread([this, t, tracker, so] {
    pb::TaskStatus s;
    s.set_task_id(t->id);
    s.set_part(t->part);
    s.set_target_id(t->target_id);
    std::unique_ptr<RemoteStage> stage;
    try {
      stage = std::make_unique<RemoteStage>(options_.stage, options_.rig.stage);
      uint64_t seen = 0;
      stage::StagePosition seen_stage;
      control::ServoIO io;
      io.stage = stage.get();
      io.capture = [&] {
        std::unique_lock<std::mutex> lock(frames_mu_);
        if (!frames_cv_.wait_for(lock, 10s, [&] { return t->cancel || (task_frames_ && task_frame_ > seen); }))
          throw InputError("vision node: no camera frame for 10 s");
        if (t->cancel) throw TaskCancelled{};
        seen = task_frame_;
        seen_stage = task_frame_stage_;
        ++t->frames;
        return *task_frames_;
      };
      io.frame_stage = [&]() -> std::optional<stage::StagePosition> { return seen_stage; };
      io.wait = [&](double) {  // the next capture waits for the camera's next frame
        if (t->cancel) throw TaskCancelled{};
      };
      const control::ServoResult r = control::center_target(*tracker, 0, high_view_, io, so);
      s.set_state(r.succeeded ? pb::TASK_SUCCEEDED : pb::TASK_FAILED);
      s.set_reason(r.reason);
      s.set_residual_px(r.residual_px);
      s.set_residual_um(r.residual_um);
    } catch (const TaskCancelled&) {
      std::string why;
      {
        std::lock_guard<std::mutex> lock(t->mu);
        why = t->cancel_reason;
      }
      s.set_state(pb::TASK_CANCELLED);
      s.set_reason(why);
      try {
        stage->stop(why);
      } catch (const std::exception& e) {
        s.set_reason(why + " (stopping the stage: " + e.what() + ")");
      }
    } catch (const std::exception& e) {
      s.set_state(pb::TASK_FAILED);
      s.set_reason(e.what());
      try {
        if (stage) stage->stop(std::string("vision task failed: ") + e.what());
      } catch (const std::exception&) {
      }
    }
    s.set_frames(t->frames);
    s.set_time_s(seconds(Clock::now() - t->started));
    stage.reset();
    std::lock_guard<std::mutex> lock(t->mu);
    t->result = s;
    t->done = true;
  });
  task_ = std::move(task);
}

void VisionNode::cancel_task(const std::string& why) {
  if (!task_) return;
  {
    std::lock_guard<std::mutex> lock(task_->mu);
    if (task_->cancel_reason.empty()) task_->cancel_reason = why;
  }
  {
    std::lock_guard<std::mutex> lock(frames_mu_);
    task_->cancel = true;
  }
  frames_cv_.notify_all();
  task_->thread.join();  // the task has stopped the stage when this returns
  finish_task_if_done();
}

void VisionNode::finish_task_if_done() {
  if (!task_ || !task_->done) return;
  if (task_->thread.joinable()) task_->thread.join();
  {
    std::lock_guard<std::mutex> lock(task_->mu);
    last_task_ = task_->result;
  }
  task_.reset();
  const pb::TaskStatus& s = *last_task_;
  log("task " + s.task_id() + ": " + pb::TaskState_Name(s.state()) + (s.reason().empty() ? "" : ": " + s.reason()) +
      " after " + std::to_string(s.frames()) + " frames, residual " + std::to_string(s.residual_px()) + " px");
  pb::Telemetry t;
  *t.mutable_task_status() = s;
  publisher_->publish("vision.task", std::move(t));
}

void VisionNode::publish_task_progress() {
  pb::Telemetry t;
  pb::TaskStatus* s = t.mutable_task_status();
  s->set_task_id(task_->id);
  s->set_state(pb::TASK_RUNNING);
  s->set_part(task_->part);
  s->set_target_id(task_->target_id);
  s->set_frames(task_->frames);
  s->set_time_s(seconds(Clock::now() - task_->started));
  // The loop's own view of the part: how far it is from the high zoom's centre.
  for (const auto& st : last_states_)
    if (st.id() == task_->target_id && st.tracked() && high_view_ < st.views_size()) {
      const geometry::ViewGeometry& g = views_[size_t(high_view_)];
      const cv::Point2d centre((g.size_px.width - 1) / 2.0, (g.size_px.height - 1) / 2.0);
      const pb::ViewObservation& o = st.views(high_view_);
      const cv::Point2d at = o.found() ? cv::Point2d(o.x_px(), o.y_px()) : g.to_px(cv::Point2d(st.x_um(), st.y_um()));
      s->set_residual_px(cv::norm(at - centre));
      s->set_residual_um(cv::norm(g.to_um(at) - g.to_um(centre)));
    }
  publisher_->publish("vision.task", std::move(t));
}

pb::Reply VisionNode::task_status(const pb::Envelope& e) {
  const std::string& id = e.get_task_status().task_id();
  if (task_ && (id.empty() || id == task_->id)) {
    pb::TaskStatus s;
    s.set_task_id(task_->id);
    s.set_state(pb::TASK_RUNNING);
    s.set_part(task_->part);
    s.set_target_id(task_->target_id);
    s.set_frames(task_->frames);
    s.set_time_s(seconds(Clock::now() - task_->started));
    return reply_with_task(e.command_id(), s);
  }
  if (last_task_ && (id.empty() || id == last_task_->task_id())) return reply_with_task(e.command_id(), *last_task_);
  return net::error_reply(
      e.command_id(), pb::UNKNOWN_TASK,
      id.empty() ? "no task has run on this node" : "no task '" + id + "' here (or the node restarted)");
}

pb::Reply VisionNode::handle(const pb::Envelope& e) {
  switch (e.payload_case()) {
    case pb::Envelope::kListTargets: {
      pb::Reply r = net::ok_reply(e.command_id());
      *r.mutable_targets() = target_list();
      return r;
    }
    case pb::Envelope::kAddTarget:
      return add_target(e);
    case pb::Envelope::kRemoveTarget:
      return remove_target(e);
    case pb::Envelope::kGetFrames:
      return get_frames(e);
    case pb::Envelope::kStreamFrames: {
      const pb::StreamFrames& s = e.stream_frames();
      if (!s.enable()) {
        stream_.reset();
        return net::ok_reply(e.command_id());
      }
      Stream st;
      st.views.assign(s.views().begin(), s.views().end());
      for (int v : st.views)
        if (v < 0 || size_t(v) >= cameras_->count())
          return net::error_reply(e.command_id(), pb::BAD_ARGUMENT,
                                  "stream_frames.views: no view " + std::to_string(v));
      st.quality = s.jpeg_quality() == 0 ? 80 : s.jpeg_quality();
      if (st.quality < 1 || st.quality > 100)
        return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "stream_frames.jpeg_quality: must be 1-100");
      st.max_fps = s.max_fps() > 0 ? s.max_fps() : 10;
      if (s.lease_s() < 0) return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, "stream_frames.lease_s: negative");
      st.raw = s.raw();
      st.until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(s.lease_s() > 0 ? s.lease_s() : 10));
      st.next = Clock::now();
      stream_ = std::move(st);
      return net::ok_reply(e.command_id());
    }
    case pb::Envelope::kSetPipeline:
      return set_pipeline(e);
    case pb::Envelope::kCenterTarget:
      return center_target(e);
    case pb::Envelope::kGetTaskStatus:
      return task_status(e);
    case pb::Envelope::kCancelTask: {
      if (!task_) return net::error_reply(e.command_id(), pb::UNKNOWN_TASK, "no task is running");
      cancel_task("cancelled by client '" + e.client() + "'" +
                  (e.cancel_task().reason().empty() ? "" : ": " + e.cancel_task().reason()));
      return reply_with_task(e.command_id(), *last_task_);
    }
    case pb::Envelope::kTakeOver: {
      operator_in_control_ = true;
      pb::Reply r = net::ok_reply(e.command_id());
      if (task_) {
        interrupted_ = task_->request;
        interrupted_part_ = task_->part;
        interrupted_->set_part(task_->part);
        interrupted_->set_by_id(true);
        interrupted_->set_target_id(task_->target_id);
        cancel_task("the operator took over" + (e.take_over().reason().empty() ? "" : ": " + e.take_over().reason()));
        *r.mutable_task() = *last_task_;
      }
      log("the operator ('" + e.client() + "') took over the stage");
      return r;
    }
    case pb::Envelope::kHandBack: {
      operator_in_control_ = false;
      log("the operator ('" + e.client() + "') handed the stage back");
      pb::Reply r = net::ok_reply(e.command_id());
      if (e.hand_back().resume() && interrupted_ && !task_) {
        const bool known = std::any_of(targets_.begin(), targets_.end(),
                                       [&](const Target& t) { return t.id == interrupted_->target_id(); });
        if (known) {
          start_task(e.command_id(), *interrupted_, interrupted_->target_id());
          log("task " + e.command_id() + ": resumes centring " + interrupted_part_);
          pb::TaskStatus s;
          s.set_task_id(task_->id);
          s.set_state(pb::TASK_RUNNING);
          s.set_part(task_->part);
          s.set_target_id(task_->target_id);
          *r.mutable_task() = s;
        }
      }
      interrupted_.reset();
      return r;
    }
    case pb::Envelope::kHeartbeat:
      return net::ok_reply(e.command_id());
    default:
      break;
  }
  return net::error_reply(e.command_id(), pb::UNKNOWN_PAYLOAD,
                          "the vision node does not serve " + net::payload_name(e));
}

}  // namespace multiscope::nodes
