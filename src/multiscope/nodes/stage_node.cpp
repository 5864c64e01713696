#include "multiscope/nodes/stage_node.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "multiscope/common/error.h"
#include "multiscope/nodes/move_states.h"
#include "multiscope/stage/open_stage.h"

namespace multiscope::nodes {

namespace pb = net::pb;

namespace {
constexpr std::size_t kCompletionsKept = 256;

std::string position_file(const std::string& dir) {
  return (std::filesystem::path(dir) / "stage-position.pb").string();
}

stage::StagePosition load_position(const std::string& dir, const stage::StageTravel& t) {
  if (dir.empty()) return {0, 0, t.z_min_um};
  std::ifstream f(position_file(dir), std::ios::binary);
  if (!f) return {0, 0, t.z_min_um};
  std::ostringstream ss;
  ss << f.rdbuf();
  pb::StagePosition p;
  if (!p.ParseFromString(ss.str())) throw InputError(position_file(dir) + ": not a stage position file");
  return {p.x_um(), p.y_um(), p.z_um()};
}
}  // namespace

StageNode::StageNode(StageNodeOptions options) : options_(std::move(options)), context_(1) {
  if (!(options_.watchdog_ms > 0)) throw InputError("stage node: watchdog_ms must be positive");
  if (!(options_.publish_hz > 0)) throw InputError("stage node: publish_hz must be positive");
  if (!options_.state_dir.empty()) std::filesystem::create_directories(options_.state_dir);
  // The ZAP handler is bound before any CURVE socket, so no handshake slips past it.
  if (options_.curve || options_.security.authenticate_telemetry)
    zap_ = std::make_unique<net::ZapHandler>(context_, options_.security.authorised_client_keys, options_.log);
  net::RequestServerOptions so;
  so.endpoint = options_.command_endpoint;
  so.curve = options_.curve;
  so.server_keys = options_.security.server_keys;
  if (!options_.state_dir.empty())
    so.reply_journal = (std::filesystem::path(options_.state_dir) / "stage-replies.journal").string();
  // Reads are harmless to repeat; everything that changes the stage is remembered.
  so.remembered = [](const pb::Envelope& e) {
    return e.has_move_to() || e.has_move_by() || e.has_stop() || e.has_home() || e.has_set_velocity() ||
           e.has_arm_move_to() || e.has_set_jaws() || e.has_turn_wrist();
  };
  so.log = options_.log;
  server_ = std::make_unique<net::RequestServer>(context_, so);
  net::PublisherOptions po;
  po.endpoint = options_.telemetry_endpoint;
  po.source = "stage";
  po.curve = options_.security.authenticate_telemetry;
  po.server_keys = options_.security.server_keys;
  publisher_ = std::make_unique<net::Publisher>(context_, po);
  if (stage::parse_stage_uri(options_.stage_driver).driver == stage::StageDriver::simulated) {
    auto sim = std::make_unique<stage::SimulatedStage>(options_.travel, stage::StageDynamics{},
                                                       load_position(options_.state_dir, options_.travel));
    sim_ = sim.get();
    stage_ = std::move(sim);
  } else {
    stage_ = stage::open_stage(options_.stage_driver, options_.travel);  // keeps its own position
  }
  if (options_.manipulator_driver == "sim") {
    // The arm starts at the top of its travel: clear of the plate and the parts.
    const stage::StageTravel& t = options_.manipulator_travel;
    auto arm = std::make_unique<stage::SimulatedManipulator>(
        t, stage::JawLimits{}, stage::StageDynamics{},
        options_.manipulator_start.value_or(stage::StagePosition{0, 0, t.z_max_um}));
    arm_sim_ = arm.get();
    arm_ = std::move(arm);
  } else if (!options_.manipulator_driver.empty()) {
    throw InputError("stage node: unknown manipulator driver '" + options_.manipulator_driver + "' (use sim, or none)");
  }
  if (options_.world) {
    if (!sim_ || !arm_sim_)
      throw InputError("stage node: a simulated world needs the simulated stage and the simulated manipulator");
    arm_sim_->set_contact([w = options_.world](const stage::StagePosition& p) { return w->contact_width_um(p); });
    advance_simulation(0);
  }
  last_advance_ = next_publish_ = started_ = Clock::now();
}

void StageNode::advance_simulation(double dt_s) {
  // Steps of at most 5 ms: a jaw moves a few micrometres in one, so it meets a part rather than passing it.
  do {
    const double h = std::min(dt_s, 0.005);
    if (sim_) sim_->advance(h);
    if (arm_sim_) arm_sim_->advance(h);
    if (options_.world) {
      const ArmPose arm{arm_->position(), arm_->wrist_angle_deg(), arm_->jaw_width_um()};
      for (std::string& e : options_.world->update(stage_->position(), arm)) {
        log("world: " + e);
        world_events_.push_back(std::move(e));
      }
    }
    dt_s -= h;
  } while (dt_s > 0);
}

StageNode::~StageNode() {
  if (stage_ && stage_->moving()) stage_->stop("stage node shut down");
  if (arm_) arm_->stop("stage node shut down");
  save_position();
  // Sockets close before the ZAP handler and the context.
  publisher_.reset();
  server_.reset();
  zap_.reset();
}

void StageNode::log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

void StageNode::run(const std::atomic<bool>& stop) {
  while (!stop) turn(std::chrono::milliseconds(1));
}

void StageNode::observe(const pb::Envelope& e) { motions_.heard(e.client(), Clock::now()); }

pb::Reply StageNode::answer(const std::string& request_bytes) {
  return server_->respond(
      request_bytes.data(), request_bytes.size(), "in-process", [this](const pb::Envelope& e) { return handle(e); },
      [this](const pb::Envelope& e) { observe(e); });
}

void StageNode::turn(std::chrono::milliseconds max_wait) {
  server_->serve_for(
      max_wait, [this](const pb::Envelope& e) { return handle(e); }, [this](const pb::Envelope& e) { observe(e); });
  const auto now = Clock::now();
  advance_simulation(std::chrono::duration<double>(now - last_advance_).count());
  last_advance_ = now;
  collect_finished_moves();
  check_watchdog(now);
  collect_finished_moves();
  if (now >= next_publish_) {
    publish_position();
    save_position();
    const auto period =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / options_.publish_hz));
    next_publish_ += period;
    if (next_publish_ < now) next_publish_ = now + period;  // fell behind: skip, do not burst
  }
}

pb::StagePosition StageNode::position_message() const {
  const stage::StagePosition p = stage_->position();
  pb::StagePosition m;
  m.set_x_um(p.x_um);
  m.set_y_um(p.y_um);
  m.set_z_um(p.z_um);
  m.set_moving(stage_->moving());
  m.set_velocity_um_s(stage_->velocity());
  m.set_clock_s(sim_ ? sim_->clock_s() : std::chrono::duration<double>(Clock::now() - started_).count());
  return m;
}

void StageNode::publish_position() {
  pb::Telemetry t;
  *t.mutable_stage_position() = position_message();
  publisher_->publish("stage.position", t);
  if (!arm_) return;
  pb::Telemetry a;
  *a.mutable_arm_state() = arm_message();
  publisher_->publish("stage.arm", a);
  if (!options_.world) return;
  pb::Telemetry w;
  *w.mutable_sim_world() = options_.world->state();
  for (const std::string& e : world_events_) w.mutable_sim_world()->add_events(e);
  world_events_.clear();
  publisher_->publish("stage.world", w);
}

void StageNode::fill_position(pb::Reply& reply) const {
  *reply.mutable_position() = position_message();
  if (arm_) *reply.mutable_arm_state() = arm_message();
}

void StageNode::save_position() {
  if (options_.state_dir.empty() || !stage_) return;
  const stage::StagePosition p = stage_->position();
  if (p.x_um == saved_position_.x_um && p.y_um == saved_position_.y_um && p.z_um == saved_position_.z_um) return;
  pb::StagePosition m;
  m.set_x_um(p.x_um), m.set_y_um(p.y_um), m.set_z_um(p.z_um);
  // Written beside and renamed over, so a kill never leaves half a file.
  const std::string path = position_file(options_.state_dir), tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << net::serialize(m);
    if (!f) {
      log("cannot write " + tmp);
      return;
    }
  }
  std::filesystem::rename(tmp, path);
  saved_position_ = p;
}

void StageNode::remember_completion(const pb::MoveCompletion& c) {
  if (!completions_.count(c.move_command_id())) completion_order_.push_back(c.move_command_id());
  completions_[c.move_command_id()] = c;
  while (completion_order_.size() > kCompletionsKept) {
    completions_.erase(completion_order_.front());
    completion_order_.pop_front();
  }
}

StageNode::Poll StageNode::stage_poll(std::future<stage::MoveResult> f) const {
  auto result = std::make_shared<std::future<stage::MoveResult>>(std::move(f));
  return [this, result]() -> std::optional<pb::MoveCompletion> {
    if (result->wait_for(std::chrono::seconds(0)) != std::future_status::ready) return std::nullopt;
    const stage::MoveResult r = result->get();
    pb::MoveCompletion c;
    c.set_state(move_state_of(r.status));
    c.set_reason(r.reason);
    *c.mutable_position() = position_message();
    c.mutable_position()->set_x_um(r.position.x_um);
    c.mutable_position()->set_y_um(r.position.y_um);
    c.mutable_position()->set_z_um(r.position.z_um);
    c.set_duration_s(r.duration_s);
    return c;
  };
}

void StageNode::collect_finished_moves() {
  if (motions_.empty()) return;
  const std::vector<pb::MoveCompletion> ended = motions_.collect();
  for (const pb::MoveCompletion& c : ended) {
    remember_completion(c);
    pb::Telemetry t;
    *t.mutable_move_completion() = c;
    publisher_->publish("stage.move", t);
  }
  if (!ended.empty()) save_position();
}

void StageNode::stop_device(const std::string& device, const std::string& why) {
  if (device.empty() || device == "stage") stage_->stop(why);
  if (arm_ && (device.empty() || device == "arm")) arm_->stop(why);
}

void StageNode::check_watchdog(Clock::time_point now) {
  for (const SilentMotion& s : motions_.newly_silent(now, options_.watchdog_ms)) {
    const std::string device = s.part == "stage" ? "stage" : "arm";
    char why[200];
    std::snprintf(why, sizeof why, "watchdog: no command or heartbeat from client '%s' for %.0f ms (timeout %.0f ms)",
                  s.client.c_str(), s.silent_ms, options_.watchdog_ms);
    log("stopped the " + device + ": " + why);
    ++watchdog_stops_;
    pb::Telemetry t;
    pb::WatchdogStop* w = t.mutable_watchdog_stop();
    w->set_client(s.client);
    w->set_silent_ms(s.silent_ms);
    w->set_timeout_ms(options_.watchdog_ms);
    w->set_move_command_id(s.command_id);
    w->set_device(device);
    stop_device(device, why);
    publisher_->publish("stage.watchdog", t);
  }
}

pb::Reply StageNode::start_move(const pb::Envelope& e, const std::string& part, Poll poll) {
  // A new move supersedes the running one of the same part: the device ended that one first.
  collect_finished_moves();
  if (std::optional<pb::MoveCompletion> now = poll()) {  // refused at once (limits), the reason passed on
    pb::Reply reply = net::error_reply(e.command_id(), pb::REFUSED, now->reason());
    pb::MoveCompletion* c = reply.mutable_move();
    *c = *now;
    c->set_move_command_id(e.command_id());
    remember_completion(*c);
    log("refused " + net::payload_name(e) + " from '" + e.client() + "': " + now->reason());
    return reply;
  }
  // One line per executed move: a command is never executed twice, also across restarts.
  log("executing " + net::payload_name(e) + " " + e.command_id() + " from '" + e.client() + "'");
  ActiveMotion m;
  m.command_id = e.command_id();
  m.client = e.client();
  m.poll = std::move(poll);
  motions_.start(part, std::move(m), Clock::now());
  pb::Reply reply = net::ok_reply(e.command_id());
  pb::MoveCompletion* c = reply.mutable_move();
  c->set_move_command_id(e.command_id());
  c->set_state(pb::MOVING);
  *c->mutable_position() = position_message();
  if (part != "stage") *c->mutable_arm() = arm_message();
  return reply;
}

pb::Reply StageNode::handle(const pb::Envelope& e) {
  const double timeout_default = options_.default_move_timeout_s;
  switch (e.payload_case()) {
    case pb::Envelope::kMoveTo: {
      const pb::MoveTo& m = e.move_to();
      stage::MoveRequest r;
      r.target = {m.x_um(), m.y_um(), m.z_um()};
      r.speed_um_s = m.speed_um_s();
      r.timeout_s = m.timeout_s() > 0 ? m.timeout_s() : timeout_default;
      return start_move(e, "stage", stage_poll(stage_->move_to(r)));
    }
    case pb::Envelope::kMoveBy: {
      const pb::MoveBy& m = e.move_by();
      const stage::StagePosition p = stage_->position();
      stage::MoveRequest r;
      r.target = {p.x_um + m.dx_um(), p.y_um + m.dy_um(), p.z_um + m.dz_um()};
      r.speed_um_s = m.speed_um_s();
      r.timeout_s = m.timeout_s() > 0 ? m.timeout_s() : timeout_default;
      return start_move(e, "stage", stage_poll(stage_->move_to(r)));
    }
    case pb::Envelope::kHome: {
      if (!sim_) return start_move(e, "stage", stage_poll(stage_->home()));  // a controller references its axes
      stage::MoveRequest r;
      r.target = {0, 0, options_.travel.z_min_um};
      r.timeout_s = timeout_default;
      return start_move(e, "stage", stage_poll(stage_->move_to(r)));
    }
    case pb::Envelope::kStop: {
      const std::string& device = e.stop().device();
      if (!device.empty() && device != "stage" && device != "arm")
        return net::error_reply(e.command_id(), pb::BAD_ARGUMENT,
                                "stop.device: '" + device + "' is not a device here (stage, arm, or empty for both)");
      const std::string why = e.stop().reason().empty() ? "stop from client '" + e.client() + "'"
                                                        : "stop from client '" + e.client() + "': " + e.stop().reason();
      stop_device(device, why);
      collect_finished_moves();
      pb::Reply reply = net::ok_reply(e.command_id());
      fill_position(reply);
      return reply;
    }
    case pb::Envelope::kSetVelocity: {
      try {
        stage_->set_velocity(e.set_velocity().speed_um_s());
      } catch (const InputError& err) {
        return net::error_reply(e.command_id(), pb::REFUSED, err.what());
      }
      pb::Reply reply = net::ok_reply(e.command_id());
      fill_position(reply);
      return reply;
    }
    case pb::Envelope::kGetPosition:
    case pb::Envelope::kHeartbeat: {
      pb::Reply reply = net::ok_reply(e.command_id());
      fill_position(reply);
      return reply;
    }
    case pb::Envelope::kGetMoveStatus: {
      const std::string& id = e.get_move_status().move_command_id();
      pb::Reply reply = net::ok_reply(e.command_id());
      if (motions_.running(id)) {
        pb::MoveCompletion* c = reply.mutable_move();
        c->set_move_command_id(id);
        c->set_state(pb::MOVING);
        *c->mutable_position() = position_message();
        if (arm_) *c->mutable_arm() = arm_message();
        return reply;
      }
      const auto it = completions_.find(id);
      if (it == completions_.end())
        return net::error_reply(e.command_id(), pb::UNKNOWN_MOVE,
                                "no move '" + id + "' here (not sent, too old, or the node restarted during it)");
      *reply.mutable_move() = it->second;
      return reply;
    }
    case pb::Envelope::kArmMoveTo:
    case pb::Envelope::kSetJaws:
    case pb::Envelope::kTurnWrist:
      return handle_arm(e);
    default:
      break;  // another node's request
  }
  return net::error_reply(e.command_id(), pb::UNKNOWN_PAYLOAD, "the stage node does not serve " + net::payload_name(e));
}

}  // namespace multiscope::nodes
