#include "multiscope/nodes/operator_node.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::nodes {

namespace pb = net::pb;
using namespace std::chrono_literals;

namespace {
const char* device_name(MasterTarget t) { return t == MasterTarget::arm ? "arm" : "stage"; }
}  // namespace

OperatorNode::OperatorNode(OperatorNodeOptions options, std::unique_ptr<MasterDevice> master)
    : options_(std::move(options)), master_(std::move(master)), context_(1) {
  if (!master_) throw InputError("operator node: no master device");
  relayed_ = dynamic_cast<RelayedMaster*>(master_.get());
  if (!(options_.scale_um_per_mm > 0)) throw InputError("operator node: scale_um_per_mm must be positive");
  if (!(options_.input_timeout_ms > 0)) throw InputError("operator node: input_timeout_ms must be positive");
  if (!(options_.rate_hz > 0 && options_.rate_hz <= 1000))
    throw InputError("operator node: rate_hz must be in (0, 1000]");
  if (!(options_.lookahead_s > 0)) throw InputError("operator node: lookahead_s must be positive");
  if (options_.curve)
    zap_ = std::make_unique<net::ZapHandler>(context_, options_.security.authorised_client_keys, options_.log);
  net::RequestServerOptions so;
  so.endpoint = options_.command_endpoint;
  so.curve = options_.curve;
  so.server_keys = options_.security.server_keys;
  so.remembered = [](const pb::Envelope&) { return false; };  // status reads only
  so.log = options_.log;
  server_ = std::make_unique<net::RequestServer>(context_, so);
  stage_ = std::make_unique<net::RequestClient>(context_, options_.stage);
  if (options_.vision) vision_ = std::make_unique<net::RequestClient>(context_, *options_.vision);
}

OperatorNode::~OperatorNode() {
  if (moving_) {
    try {
      stop_motion("operator node shut down");
    } catch (const std::exception&) {
    }
  }
  stage_.reset();
  vision_.reset();
  server_.reset();
  zap_.reset();
}

void OperatorNode::log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

void OperatorNode::event(const std::string& name, const std::string& detail) {
  log(name + (detail.empty() ? "" : ": " + detail));
  if (options_.on_event) options_.on_event(name, detail);
}

void OperatorNode::run(const std::atomic<bool>& stop) {
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / options_.rate_hz));
  auto next = Clock::now();
  bool said_finished = false;
  while (!stop && !quit_) {
    turn();
    if (master_->finished() && !said_finished) event("script_end"), said_finished = true;
    next += period;
    const auto now = Clock::now();
    if (next < now) next = now;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(next - now);
    server_->serve_for(left, [this](const pb::Envelope& e) { return handle(e); });
  }
  if (moving_) stop_motion(quit_ ? "the operator quit" : "operator node stopped");
}

pb::Reply OperatorNode::handle(const pb::Envelope& e) {
  if (e.has_master_input()) {
    if (!relayed_)
      return net::error_reply(e.command_id(), pb::REFUSED,
                              "this operator node's master is the " + master_->describe() +
                                  ", not the page's (start it with --master page)");
    const std::string why = relayed_->offer(e.master_input());
    if (!why.empty()) return net::error_reply(e.command_id(), pb::BAD_ARGUMENT, why);
  } else if (!e.has_get_operator_status()) {
    return net::error_reply(e.command_id(), pb::UNKNOWN_PAYLOAD,
                            "the operator node serves get_operator_status and master_input only");
  }
  pb::Reply r = net::ok_reply(e.command_id());
  *r.mutable_operator_status() = status();
  return r;
}

pb::Reply OperatorNode::answer(const std::string& request_bytes) {
  return server_->respond(request_bytes.data(), request_bytes.size(), "in-process",
                          [this](const pb::Envelope& e) { return handle(e); });
}

pb::OperatorStatus OperatorNode::status() const {
  pb::OperatorStatus s;
  s.set_in_control(in_control_);
  s.set_input_fresh(input_fresh_);
  s.set_dead_man(dead_man_);
  s.set_moving(moving_);
  s.set_vx_um_s(velocity_um_s_.x);
  s.set_vy_um_s(velocity_um_s_.y);
  s.set_vz_um_s(velocity_um_s_.z);
  s.set_force_x_n(force_n_.x);
  s.set_force_y_n(force_n_.y);
  s.set_force_z_n(force_n_.z);
  s.set_master(master_->describe());
  s.set_last_stop_reason(last_stop_reason_);
  s.set_device(device_name(target_));
  if (relayed_) {
    s.set_input_seq(relayed_->last_seq());
    s.set_input_source(relayed_->source());
  }
  return s;
}

void OperatorNode::turn() {
  const std::optional<MasterSample> s = master_->poll();
  const auto now = Clock::now();
  if (s) {
    last_input_ = now;
    had_input_ = true;
    dead_man_ = s->dead_man;
    sample_scale_um_per_mm_ = s->scale_um_per_mm;
    if (s->target != target_) switch_target(s->target);
    if (s->quit) quit_ = true;
    if (s->take_over && !in_control_) take_over();
    if (s->hand_back && in_control_) hand_back(s->resume);
  }
  const double silent_ms = std::chrono::duration<double, std::milli>(now - last_input_).count();
  input_fresh_ = had_input_ && silent_ms <= options_.input_timeout_ms;
  cv::Point3d v(0, 0, 0);
  if (s) stylus_velocity_mm_s_ = s->velocity_mm_s;
  if (in_control_ && input_fresh_ && dead_man_) {
    v = stylus_velocity_mm_s_ * (sample_scale_um_per_mm_ > 0 ? sample_scale_um_per_mm_ : options_.scale_um_per_mm);
    const double speed = cv::norm(v), limit = target_travel().max_speed_um_s;
    if (speed > limit) v *= limit / speed;
  }
  velocity_um_s_ = v;
  if (cv::norm(v) > 1e-9) {
    command_motion(v);
  } else if (moving_) {
    char why[120];
    if (!in_control_)
      std::snprintf(why, sizeof why, "the operator handed back");
    else if (!input_fresh_)
      std::snprintf(why, sizeof why, "dead-man: no input from the master for %.0f ms (limit %.0f ms)", silent_ms,
                    options_.input_timeout_ms);
    else if (!dead_man_)
      std::snprintf(why, sizeof why, "dead-man: the enabling button was released");
    else
      std::snprintf(why, sizeof why, "the stylus is at rest");
    stop_motion(why);
  }
  force_n_ = wall_force(v);
  master_->apply_force(force_n_);
}

void OperatorNode::note_position(const pb::StagePosition& p) { position_um_ = {p.x_um(), p.y_um(), p.z_um()}; }
void OperatorNode::note_arm(const pb::ArmState& a) { arm_position_um_ = {a.x_um(), a.y_um(), a.z_um()}; }

// Where the stage and the arm are now: what the next motion starts from.
void OperatorNode::read_positions() {
  pb::Envelope g;
  g.mutable_get_position();
  const std::optional<pb::Reply> p = stage_->request(g);
  if (!p || !p->ok()) return;
  note_position(p->position());
  if (p->has_arm_state()) note_arm(p->arm_state());
}

const stage::StageTravel& OperatorNode::target_travel() const {
  return target_ == MasterTarget::arm && options_.arm_travel ? *options_.arm_travel : options_.travel;
}
cv::Point3d& OperatorNode::target_position() { return target_ == MasterTarget::arm ? arm_position_um_ : position_um_; }
const cv::Point3d& OperatorNode::target_position() const {
  return target_ == MasterTarget::arm ? arm_position_um_ : position_um_;
}

// The motion moves to the other device: the one moving stops first, and the
// new one starts from where it is.
void OperatorNode::switch_target(MasterTarget target) {
  if (target == MasterTarget::arm && !options_.arm_travel) return;  // a relayed sample was checked; a script may not
  if (moving_) stop_motion(std::string("the operator switched to the ") + device_name(target));
  target_ = target;
  read_positions();
  event("device", device_name(target));
}

void OperatorNode::take_over() {
  std::string detail;
  if (vision_) {
    pb::Envelope e;
    e.mutable_take_over()->set_reason("operator");
    const std::optional<pb::Reply> r = vision_->request(e);
    if (!r)
      detail = "the vision node did not answer; taking the stage anyway";
    else if (!r->ok())
      detail = "vision node: " + r->reason();
    else if (r->has_task())
      detail = "task " + r->task().task_id() + " " + pb::TaskState_Name(r->task().state()) + ": " + r->task().reason();
  }
  read_positions();
  in_control_ = true;
  event("take_over", detail);
}

void OperatorNode::hand_back(bool resume) {
  if (moving_) stop_motion("the operator handed back");
  in_control_ = false;
  std::string detail;
  if (vision_) {
    pb::Envelope e;
    e.mutable_hand_back()->set_resume(resume);
    const std::optional<pb::Reply> r = vision_->request(e);
    if (!r)
      detail = "the vision node did not answer";
    else if (r->has_task())
      detail = "task " + r->task().task_id() + " resumed";
  }
  event("hand_back", detail);
}

void OperatorNode::command_motion(const cv::Point3d& v) {
  const stage::StageTravel& t = target_travel();
  const bool arm = target_ == MasterTarget::arm;
  cv::Point3d& position_um = target_position();
  cv::Point3d target = position_um + v * options_.lookahead_s;
  target.x = std::clamp(target.x, t.x_min_um, t.x_max_um);
  target.y = std::clamp(target.y, t.y_min_um, t.y_max_um);
  target.z = std::clamp(target.z, t.z_min_um, t.z_max_um);
  if (cv::norm(target - position_um) < 1e-6) {  // against the travel's end: nothing to do
    if (moving_) stop_motion("at the end of the travel");
    return;
  }
  pb::Envelope e;
  const double speed = std::min(cv::norm(v), t.max_speed_um_s);
  if (arm) {
    pb::ArmMoveTo* m = e.mutable_arm_move_to();
    m->set_x_um(target.x), m->set_y_um(target.y), m->set_z_um(target.z);
    m->set_speed_um_s(speed), m->set_timeout_s(5);
  } else {
    pb::MoveTo* m = e.mutable_move_to();
    m->set_x_um(target.x), m->set_y_um(target.y), m->set_z_um(target.z);
    m->set_speed_um_s(speed), m->set_timeout_s(5);
  }
  const std::optional<pb::Reply> r = stage_->request(e);
  if (!r) {
    log("the stage node did not answer a move");
    moving_ = false;
    return;
  }
  auto note = [&](const pb::MoveCompletion& c) {
    if (arm)
      note_arm(c.arm());
    else
      note_position(c.position());
  };
  if (!r->ok()) {
    log("move refused: " + r->reason());
    if (r->has_move()) note(r->move());
    return;
  }
  note(r->move());
  if (!moving_) event("moving");
  moving_ = true;
}

void OperatorNode::stop_motion(const std::string& why) {
  pb::Envelope e;
  e.mutable_stop()->set_reason("operator: " + why);
  if (options_.arm_travel) e.mutable_stop()->set_device(device_name(target_));
  const std::optional<pb::Reply> r = stage_->request(e);
  if (r && r->ok() && r->has_position()) note_position(r->position());
  if (r && r->ok() && r->has_arm_state()) note_arm(r->arm_state());
  moving_ = false;
  last_stop_reason_ = why;
  event("stop", why);
}

cv::Point3d OperatorNode::wall_force(const cv::Point3d& v) const {
  // A spring pushing back against motion towards a travel limit, from wall_um away.
  const stage::StageTravel& t = target_travel();
  const cv::Point3d& position_um = target_position();
  auto axis = [&](double p, double vel, double lo, double hi) {
    if (vel > 0 && hi - p < options_.wall_um) return -options_.wall_n_per_um * (options_.wall_um - (hi - p));
    if (vel < 0 && p - lo < options_.wall_um) return options_.wall_n_per_um * (options_.wall_um - (p - lo));
    return 0.0;
  };
  return {axis(position_um.x, v.x, t.x_min_um, t.x_max_um), axis(position_um.y, v.y, t.y_min_um, t.y_max_um),
          axis(position_um.z, v.z, t.z_min_um, t.z_max_um)};
}

}  // namespace multiscope::nodes
