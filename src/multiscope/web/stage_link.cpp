#include "multiscope/web/stage_link.h"

#include <chrono>

#include "multiscope/common/error.h"

namespace multiscope::web {

namespace {
const char* state_name(net::pb::MoveState s) {
  switch (s) {
    case net::pb::MOVING:
      return "moving";
    case net::pb::DONE:
      return "done";
    case net::pb::MOVE_REFUSED:
      return "refused";
    case net::pb::TIMED_OUT:
      return "timed out";
    case net::pb::STOPPED:
      return "stopped";
    default:
      return "unknown";
  }
}
}  // namespace

StageLink::StageLink(StageLinkOptions options) : options_(std::move(options)) {
  stage_ = std::make_unique<nodes::RemoteStage>(options_.commands, options_.travel);
  listener_ = std::thread([this] { listen(); });
}

StageLink::~StageLink() {
  quit_ = true;
  listener_.join();
}

void StageLink::listen() {
  net::Subscriber sub(context_, options_.telemetry);
  while (!quit_) {
    const auto m = sub.receive(std::chrono::milliseconds(50));
    if (!m) continue;
    std::lock_guard<std::mutex> lock(mu_);
    const auto& t = m->message;
    if (t.has_stage_position()) {
      const auto& p = t.stage_position();
      readout_.known = true;
      readout_.x_um = p.x_um();
      readout_.y_um = p.y_um();
      readout_.z_um = p.z_um();
      readout_.moving = p.moving();
      readout_sent_ns_ = t.sent_unix_ns();
    } else if (t.has_arm_state()) {
      const auto& a = t.arm_state();
      readout_.arm_known = true;
      readout_.arm_x_um = a.x_um(), readout_.arm_y_um = a.y_um(), readout_.arm_z_um = a.z_um();
      readout_.jaw_width_um = a.jaw_width_um();
      readout_.arm_moving = a.moving();
    } else if (t.has_move_completion()) {
      readout_.last_move_state = state_name(t.move_completion().state());
      readout_.last_move_reason = t.move_completion().reason();
    } else if (t.has_watchdog_stop()) {
      readout_.last_move_state = "stopped";
      readout_.last_move_reason = "watchdog: client '" + t.watchdog_stop().client() + "' went silent";
    }
  }
}

StageReadout StageLink::readout() const {
  std::lock_guard<std::mutex> lock(mu_);
  StageReadout r = readout_;
  if (r.known) r.age_s = double(net::unix_time_ns() - readout_sent_ns_) * 1e-9;
  return r;
}

void StageLink::note_refusal(std::future<stage::MoveResult>& f) {
  // A refused move's future is ready at once; a running one is left to the poller.
  if (f.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  const stage::MoveResult r = f.get();
  if (r.status == stage::MoveStatus::refused) throw InputError("stage: " + r.reason);
}

void StageLink::jog(double dx_um, double dy_um) {
  const stage::StagePosition p = stage_->position();  // asked, not the telemetry: it may be 20 ms old
  stage::MoveRequest q;
  q.target = {p.x_um + dx_um, p.y_um + dy_um, p.z_um};
  auto f = stage_->move_to(q);
  note_refusal(f);
}

void StageLink::move_to(double x_um, double y_um) {
  const stage::StagePosition p = stage_->position();
  stage::MoveRequest q;
  q.target = {x_um, y_um, p.z_um};
  auto f = stage_->move_to(q);
  note_refusal(f);
}

void StageLink::stop(const std::string& why) { stage_->stop_all(why); }

}  // namespace multiscope::web
