#include "multiscope/web/vision_link.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "multiscope/common/error.h"
#include "multiscope/web/levels_text.h"

namespace multiscope::web {

namespace pb = net::pb;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {
constexpr std::size_t kRecentFrames = 64;
constexpr double kLeaseS = 10;  // the stream lease asked for
constexpr double kRenewS = 3;   // renewed this often while watched

// A rotated box's corners: centre, length along the angle (degrees,
// counter-clockwise on screen, so y goes up for positive angles), width across.
json box_corners(double cx, double cy, double angle_deg, double length_px, double width_px) {
  const double a = angle_deg * M_PI / 180.0;
  const double ux = std::cos(a) * length_px / 2, uy = -std::sin(a) * length_px / 2;
  const double vx = std::sin(a) * width_px / 2, vy = std::cos(a) * width_px / 2;
  return json::array({{cx - ux - vx, cy - uy - vy},
                      {cx + ux - vx, cy + uy - vy},
                      {cx + ux + vx, cy + uy + vy},
                      {cx - ux + vx, cy - uy + vy}});
}

std::string task_state_name(pb::TaskState s) {
  switch (s) {
    case pb::TASK_RUNNING:
      return "running";
    case pb::TASK_SUCCEEDED:
      return "succeeded";
    case pb::TASK_FAILED:
      return "failed";
    case pb::TASK_CANCELLED:
      return "cancelled";
    default:
      return "unknown";
  }
}
}  // namespace

VisionLink::VisionLink(VisionLinkOptions options) : options_(std::move(options)) {
  for (const rig::CameraConfig& c : options_.rig.cameras) pipelines_.push_back(c.pipeline);
  latest_.resize(pipelines_.size());
  histograms_.resize(pipelines_.size());
  client_ = std::make_unique<net::RequestClient>(context_, options_.commands);
  listener_ = std::thread([this] { listen(); });
}

VisionLink::~VisionLink() {
  quit_ = true;
  frame_cv_.notify_all();
  listener_.join();
}

pb::Reply VisionLink::call(pb::Envelope e) {
  std::lock_guard<std::mutex> lock(client_mu_);
  return net::require_reply(client_->request(std::move(e)), client_->options());
}

void VisionLink::listen() {
  net::Subscriber sub(context_, options_.telemetry);
  while (!quit_) {
    renew_stream_if_watched();
    const auto m = sub.receive(std::chrono::milliseconds(50));
    if (!m) continue;
    const pb::Telemetry& t = m->message;
    if (t.has_vision_frame()) on_vision_frame(t.vision_frame());
    if (t.has_frame_images()) on_images(t.frame_images());
    if (t.has_task_status()) {
      std::lock_guard<std::mutex> lock(mu_);
      task_ = t.task_status();
    }
  }
}

void VisionLink::renew_stream_if_watched() {
  const auto now = Clock::now();
  {
    std::lock_guard<std::mutex> lock(mu_);
    const bool watched = now - last_watched_ < std::chrono::duration<double>(kLeaseS);
    if (!watched || now - stream_renewed_ < std::chrono::duration<double>(kRenewS)) return;
    stream_renewed_ = now;
  }
  pb::Envelope e;
  pb::StreamFrames* s = e.mutable_stream_frames();
  s->set_enable(true);
  s->set_max_fps(options_.stream_fps);
  s->set_jpeg_quality(options_.jpeg_quality);
  s->set_lease_s(kLeaseS);
  try {
    call(std::move(e));
  } catch (const RuntimeFailure&) {
    // The vision node is away; the next renewal tries again.
  }
}

void VisionLink::on_vision_frame(const pb::VisionFrame& f) {
  std::lock_guard<std::mutex> lock(mu_);
  recent_frames_.push_back(f);
  while (recent_frames_.size() > kRecentFrames) recent_frames_.pop_front();
}

void VisionLink::on_images(const pb::FrameImages& images) {
  std::lock_guard<std::mutex> lock(mu_);
  const pb::VisionFrame* frame = nullptr;
  for (auto it = recent_frames_.rbegin(); it != recent_frames_.rend(); ++it)
    if (it->frame() == images.frame()) frame = &*it;
  for (const pb::ViewImage& image : images.views()) {
    const int v = image.view();
    if (v < 0 || std::size_t(v) >= latest_.size()) continue;
    if (image.down()) {  // no picture: the page shows why
      latest_[std::size_t(v)] = {
          images.frame(), "", {{"seq", images.frame()}, {"view", v}, {"down", true}, {"error", image.error()}}};
      continue;
    }
    const geometry::ViewGeometry& g = options_.rig.cameras[std::size_t(v)].geometry;
    json targets = json::array();
    json meta{{"seq", images.frame()}, {"view", v}};
    if (frame) {
      meta["time_s"] = frame->t_s();
      // When the camera delivered it, for the page's latency (capture to drawn); same clock on one machine.
      meta["captured_unix_ms"] = double(frame->captured_unix_ns()) * 1e-6;
      if (frame->stage_known()) meta["stage_um"] = {frame->stage().x_um(), frame->stage().y_um()};
      if (v < frame->sharpness_size()) meta["sharpness"] = frame->sharpness(v);
      for (const pb::TargetState& t : frame->targets()) {
        if (v >= t.views_size()) continue;
        const pb::ViewObservation& o = t.views(v);
        if (!o.expected()) continue;
        const double x = o.found() ? o.x_px() : o.fused_x_px(), y = o.found() ? o.y_px() : o.fused_y_px();
        const double angle = o.found() ? o.angle_deg() : g.angle_to_view_deg(t.angle_deg());
        targets.push_back(
            {{"id", t.id()},
             {"part", t.name()},
             {"found", o.found()},
             {"score", o.score()},
             {"sharpness", o.sharpness()},
             {"center_px", {x, y}},
             {"corners_px", box_corners(x, y, angle, t.length_um() / g.um_per_px(), t.width_um() / g.um_per_px())}});
      }
    }
    meta["targets"] = targets;
    if (const auto l = levels_in_pipeline(pipelines_[std::size_t(v)]))
      meta["levels"] = {{"black", l->black}, {"white", l->white}};
    latest_[std::size_t(v)] = {images.frame(), image.jpeg(), std::move(meta)};
  }
  images_received_ = Clock::now();
  frame_cv_.notify_all();
}

std::optional<ViewFrame> VisionLink::next_frame(int view, std::uint64_t after, std::chrono::milliseconds wait) {
  if (view < 0 || std::size_t(view) >= latest_.size())
    throw InputError("view " + std::to_string(view) + ": no such view");
  std::unique_lock<std::mutex> lock(mu_);
  last_watched_ = Clock::now();
  if (!frame_cv_.wait_for(lock, wait, [&] { return quit_ || latest_[std::size_t(view)].seq > after; }))
    return std::nullopt;
  if (quit_) return std::nullopt;
  return latest_[std::size_t(view)];
}

std::optional<std::vector<ViewFrame>> VisionLink::next_frames(std::uint64_t after,
                                                              std::optional<std::chrono::milliseconds> max_age,
                                                              std::chrono::milliseconds wait) {
  std::unique_lock<std::mutex> lock(mu_);
  last_watched_ = Clock::now();
  const auto newer = [&] {
    if (max_age && Clock::now() - images_received_ > *max_age) return false;
    for (const ViewFrame& f : latest_)
      if (f.seq > after) return true;
    return false;
  };
  if (!frame_cv_.wait_for(lock, wait, [&] { return quit_ || newer(); }) || quit_) return std::nullopt;
  return latest_;
}

std::pair<std::uint64_t, filter::Histogram> VisionLink::histogram(int view) {
  if (view < 0 || std::size_t(view) >= latest_.size())
    throw InputError("view " + std::to_string(view) + ": no such view");
  std::string jpeg;
  std::uint64_t seq = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    last_watched_ = Clock::now();
    if (histograms_[std::size_t(view)].first == latest_[std::size_t(view)].seq) return histograms_[std::size_t(view)];
    jpeg = latest_[std::size_t(view)].jpeg;
    seq = latest_[std::size_t(view)].seq;
  }
  if (jpeg.empty()) return {0, {}};
  const cv::Mat grey = cv::imdecode(cv::Mat(1, int(jpeg.size()), CV_8U, jpeg.data()), cv::IMREAD_GRAYSCALE);
  if (grey.empty()) throw InputError("view " + std::to_string(view) + ": the vision node's JPEG does not decode");
  std::pair<std::uint64_t, filter::Histogram> h{seq, filter::compute_histogram(grey)};
  std::lock_guard<std::mutex> lock(mu_);
  histograms_[std::size_t(view)] = h;
  return h;
}

std::string VisionLink::set_levels(int view, double black, double white) {
  if (view < 0 || std::size_t(view) >= latest_.size())
    throw InputError("view " + std::to_string(view) + ": no such view");
  std::string text;
  {
    std::lock_guard<std::mutex> lock(mu_);
    text = with_levels(pipelines_[std::size_t(view)], {black, white});
  }
  pb::Envelope e;
  e.mutable_set_pipeline()->set_camera(view);
  e.mutable_set_pipeline()->set_pipeline(text);
  const pb::Reply r = call(std::move(e));
  if (!r.ok()) net::throw_reply_error(r, "vision node");
  std::lock_guard<std::mutex> lock(mu_);
  pipelines_[std::size_t(view)] = text;
  return text;
}

int VisionLink::target_near(const std::string& part, double x_um, double y_um, double radius_um) {
  // A target of this part already tracked near the point is the one.
  pb::Envelope list;
  list.mutable_list_targets();
  const pb::Reply listed = call(std::move(list));
  if (!listed.ok()) net::throw_reply_error(listed, "vision node");
  for (const pb::TargetState& t : listed.targets().targets())
    if (t.name() == part && t.tracked() && std::hypot(t.x_um() - x_um, t.y_um() - y_um) <= radius_um) return t.id();
  pb::Envelope add;
  pb::AddTarget* a = add.mutable_add_target();
  a->set_part(part);
  a->set_near(true);
  a->set_near_x_um(x_um);
  a->set_near_y_um(y_um);
  a->set_radius_um(radius_um);
  const pb::Reply added = call(std::move(add));
  if (!added.ok()) net::throw_reply_error(added, "vision node");
  return added.targets().added_id();
}

std::string VisionLink::center_part(const std::string& part, double x_um, double y_um, double radius_um) {
  const int target_id = target_near(part, x_um, y_um, radius_um);
  pb::Envelope c;
  c.set_command_id(net::new_command_id());
  const std::string task_id = c.command_id();
  c.mutable_center_target()->set_target_id(target_id);
  c.mutable_center_target()->set_by_id(true);
  c.mutable_center_target()->set_part(part);
  const pb::Reply r = call(std::move(c));
  if (!r.ok()) net::throw_reply_error(r, "vision node");
  std::lock_guard<std::mutex> lock(mu_);
  if (r.has_task()) task_ = r.task();
  return task_id;
}

std::string VisionLink::assemble_part(const std::string& part, double x_um, double y_um, double radius_um,
                                      double goal_x_um, double goal_y_um, double goal_angle_deg,
                                      const std::string& site) {
  const int target_id = target_near(part, x_um, y_um, radius_um);
  pb::Envelope e;
  e.set_command_id(net::new_command_id());
  const std::string task_id = e.command_id();
  pb::AssembleTarget* a = e.mutable_assemble_target();
  a->set_target_id(target_id);
  a->set_by_id(true);
  a->set_part(part);
  if (site.empty())
    a->set_x_um(goal_x_um), a->set_y_um(goal_y_um), a->set_angle_deg(goal_angle_deg);
  else
    a->set_site(site);
  const pb::Reply r = call(std::move(e));
  if (!r.ok()) net::throw_reply_error(r, "vision node");
  std::lock_guard<std::mutex> lock(mu_);
  if (r.has_task()) task_ = r.task();
  return task_id;
}

bool VisionLink::cancel_task(const std::string& why) {
  pb::Envelope e;
  e.mutable_cancel_task()->set_reason(why);
  const pb::Reply r = call(std::move(e));
  if (!r.ok() && r.code() == pb::UNKNOWN_TASK) return false;
  if (!r.ok()) net::throw_reply_error(r, "vision node");
  std::lock_guard<std::mutex> lock(mu_);
  if (r.has_task()) task_ = r.task();
  return true;
}

std::string VisionLink::focus_part(const std::string& part) {
  pb::Envelope f;
  f.set_command_id(net::new_command_id());
  const std::string task_id = f.command_id();
  f.mutable_focus_target()->set_part(part);
  const pb::Reply r = call(std::move(f));
  if (!r.ok()) net::throw_reply_error(r, "vision node");
  std::lock_guard<std::mutex> lock(mu_);
  if (r.has_task()) task_ = r.task();
  return task_id;
}

namespace {
json path_json(const google::protobuf::RepeatedPtrField<pb::PathPoint>& path) {
  json points = json::array();
  for (const pb::PathPoint& p : path) points.push_back({p.x_um(), p.y_um(), p.z_um()});
  return points;
}

// An assembly's own: the goal, the leg running, the legs done, the paths, and at the end the placement.
void add_assembly(const pb::TaskStatus& t, json& status, json& result) {
  json legs = json::array();
  for (const pb::AssemblyLeg& l : t.legs())
    legs.push_back({{"name", l.name()}, {"time_s", l.time_s()}, {"ok", l.ok()}, {"why", l.why()}});
  status["goal"] = {{"x_um", t.goal_x_um()}, {"y_um", t.goal_y_um()}, {"angle_deg", t.goal_angle_deg()}};
  status["leg"] = t.leg();
  status["legs"] = legs;
  status["planned_path"] = path_json(t.planned_path());
  status["executed_path"] = path_json(t.executed_path());
  const auto measured = [](double v) { return v >= 0 ? json(v) : json(nullptr); };
  result["placement_error_um"] = measured(t.placement_error_um());
  result["angle_error_deg"] = measured(t.angle_error_deg());
  result["truth_error_um"] = t.truth_known() ? json(t.truth_error_um()) : json(nullptr);
  result["truth_angle_error_deg"] = t.truth_known() ? json(t.truth_angle_error_deg()) : json(nullptr);
}
}  // namespace

json VisionLink::task() const {
  std::lock_guard<std::mutex> lock(mu_);
  if (!task_) return json::object();
  const pb::TaskStatus& t = *task_;
  const std::string kind = t.kind().empty() ? "center" : t.kind();
  json result{{"succeeded", t.state() == pb::TASK_SUCCEEDED}, {"time_s", t.time_s()}, {"frames", t.frames()}};
  std::string progress = std::to_string(t.frames()) + " frames, ";
  if (kind == "focus") {
    result["z_um"] = t.z_um();
    result["error_um"] = t.truth_known() ? json(t.error_um()) : json(nullptr);
    progress += "z " + std::to_string(t.z_um()) + " um";
  } else if (kind == "assemble") {
    progress += t.leg().empty() ? "starting" : "leg " + t.leg();
  } else {
    result["residual_px"] = t.residual_px();
    result["residual_um"] = t.residual_um();
    progress += "residual " + std::to_string(t.residual_px()) + " px";
  }
  json status{{"task_id", t.task_id()},
              {"kind", kind},
              {"state", task_state_name(t.state())},
              {"part", t.part()},
              {"target_id", t.target_id()},
              {"progress", progress},
              {"reason", t.reason()}};
  if (kind == "assemble") add_assembly(t, status, result);
  status["result"] = result;
  return status;
}

}  // namespace multiscope::web
