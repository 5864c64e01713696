#include "multiscope/stage/device_stage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace multiscope::stage {

namespace {

std::future<MoveResult> ready(MoveResult r) {
  std::promise<MoveResult> p;
  p.set_value(std::move(r));
  return p.get_future();
}

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f s", s);
  return b;
}

std::string range(double lo, double hi) {
  char b[80];
  std::snprintf(b, sizeof b, "[%g, %g] um", lo, hi);
  return b;
}

}  // namespace

StageTravel intersect_travel(const StageTravel& rig, const ControllerInfo& c) {
  StageTravel t = rig;
  const char* names[] = {"x", "y", "z"};
  const double* rlo[] = {&rig.x_min_um, &rig.y_min_um, &rig.z_min_um};
  const double* rhi[] = {&rig.x_max_um, &rig.y_max_um, &rig.z_max_um};
  const double* clo[] = {&c.travel.x_min_um, &c.travel.y_min_um, &c.travel.z_min_um};
  const double* chi[] = {&c.travel.x_max_um, &c.travel.y_max_um, &c.travel.z_max_um};
  double* lo[] = {&t.x_min_um, &t.y_min_um, &t.z_min_um};
  double* hi[] = {&t.x_max_um, &t.y_max_um, &t.z_max_um};
  for (int i = 0; i < 3; ++i) {
    if (c.axes[size_t(i)].empty()) {
      *lo[i] = *hi[i] = 0;  // no controller axis: it stays where it is
      continue;
    }
    *lo[i] = std::max(*rlo[i], *clo[i]);
    *hi[i] = std::min(*rhi[i], *chi[i]);
    if (*lo[i] > *hi[i])
      throw InputError(std::string("stage travel: ") + names[i] + ": the rig's " + range(*rlo[i], *rhi[i]) +
                       " and the controller's " + range(*clo[i], *chi[i]) + " do not overlap");
  }
  t.max_speed_um_s = std::min(rig.max_speed_um_s, c.travel.max_speed_um_s);
  return t;
}

DeviceStage::DeviceStage(std::unique_ptr<Controller> controller, const StageTravel& rig_travel,
                         DeviceStageOptions options)
    : controller_(std::move(controller)), options_(options) {
  info_ = controller_->connect();
  limits_ = intersect_travel(rig_travel, info_);
  const double v = info_.velocity_um_s;
  velocity_um_s_ = v > 0 && std::isfinite(v) ? std::min(v, limits_.max_speed_um_s) : limits_.max_speed_um_s;
  position_ = controller_->position();
  poller_ = std::thread([this] { poll_loop(); });
}

DeviceStage::~DeviceStage() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    quit_ = true;
    if (move_) finish(MoveStatus::stopped, "stage closed");
  }
  wake_.notify_all();
  poller_.join();
}

std::array<bool, 3> DeviceStage::mapped_axes() const {
  return {!info_.axes[0].empty(), !info_.axes[1].empty(), !info_.axes[2].empty()};
}

double DeviceStage::move_timeout_s(double distance_um, double speed_um_s) const {
  return 1.5 * distance_um / std::max(speed_um_s, 1e-9) + options_.move_margin_s;
}

void DeviceStage::finish(MoveStatus s, const std::string& why) {
  const double took_s = std::chrono::duration<double>(Clock::now() - move_->started).count();
  move_->done.set_value({s, why, position_, took_s});
  move_.reset();
  wake_.notify_all();
}

std::future<MoveResult> DeviceStage::move_to(const MoveRequest& request) {
  MoveRequest r = request;
  if (r.speed_um_s == 0) r.speed_um_s = velocity();
  const std::string why = refusal_reason(limits_, r);
  if (!why.empty()) return ready({MoveStatus::refused, why, position(), 0});
  const std::array<bool, 3> axes = mapped_axes();
  const std::string unready = controller_->move_refusal(axes);
  if (!unready.empty()) return ready({MoveStatus::refused, unready, position(), 0});
  const StagePosition from = position(), target = r.target;
  const double distance = std::sqrt(std::pow(target.x_um - from.x_um, 2) + std::pow(target.y_um - from.y_um, 2) +
                                    std::pow(target.z_um - from.z_um, 2));
  Move m;
  m.axes = axes;
  m.command = controller_->describe_move(target, axes);
  m.timeout_s = std::min(r.timeout_s, move_timeout_s(distance, r.speed_um_s));
  const double speed = r.speed_um_s;
  return start(std::move(m), [&] { controller_->move(target, axes, speed); });
}

std::future<MoveResult> DeviceStage::home() {
  Move m;
  m.axes = mapped_axes();
  m.homing = true;
  m.command = "home";
  const StageTravel& t = info_.travel;
  const double span = std::max({t.x_max_um - t.x_min_um, t.y_max_um - t.y_min_um, t.z_max_um - t.z_min_um});
  // A reference move may cross the whole travel, perhaps slower than a move.
  m.timeout_s = std::max(10.0, 2 * move_timeout_s(span, velocity()));
  return start(std::move(m), [&] { controller_->start_home(); });
}

std::future<MoveResult> DeviceStage::start(Move m, const std::function<void()>& send) {
  std::lock_guard<std::mutex> order(command_mu_);
  std::unique_lock<std::mutex> lk(mu_);
  if (move_) finish(MoveStatus::stopped, m.homing ? "superseded by home" : "superseded by a new move");
  m.id = ++next_id_;
  m.started = Clock::now();
  m.deadline = m.started + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(m.timeout_s));
  const std::uint64_t id = m.id;
  std::future<MoveResult> f = m.done.get_future();
  move_ = std::move(m);
  lk.unlock();
  std::string failure;
  bool refused = false;
  try {
    send();
  } catch (const ControllerRefusal& e) {
    failure = e.what(), refused = true;
  } catch (const RuntimeFailure& e) {
    failure = e.what();
  }
  if (!failure.empty()) {
    // The command (or the one it superseded) may be running: stop rather than
    // leave the stage moving with nobody watching it.
    std::string extra;
    try {
      extra = controller_->halt();
    } catch (const RuntimeFailure& e) {
      extra = std::string("the stop failed too: ") + e.what();
    }
    failure += extra.empty() ? "; stopped" : "; " + extra;
  }
  lk.lock();
  if (move_ && move_->id == id) {
    if (!failure.empty()) {
      finish(refused ? MoveStatus::refused : MoveStatus::stopped, failure);
    } else {
      move_->sent = true;
      wake_.notify_all();
    }
  }
  return f;
}

void DeviceStage::halt(const std::string& why) {
  std::lock_guard<std::mutex> order(command_mu_);
  std::string failure, extra;
  try {
    extra = controller_->halt();
  } catch (const RuntimeFailure& e) {
    failure = e.what();
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (move_)
      finish(MoveStatus::stopped, why + (!failure.empty() ? "; the stop could not be sent: " + failure
                                         : extra.empty()  ? ""
                                                          : "; " + extra));
  }
  if (!failure.empty()) throw RuntimeFailure("stop: " + failure);
}

void DeviceStage::stop(const std::string& why) {
  try {
    halt(why);
  } catch (const RuntimeFailure&) {
    // The move's future says the stop could not be sent; stop() itself never throws.
  }
}

void DeviceStage::end_with_halt(std::uint64_t id, MoveStatus s, const std::string& why) {
  std::lock_guard<std::mutex> order(command_mu_);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!move_ || move_->id != id) return;  // superseded or stopped meanwhile
  }
  std::string extra;
  try {
    extra = controller_->halt();
  } catch (const RuntimeFailure& e) {
    extra = std::string("the stop failed: ") + e.what();
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (move_ && move_->id == id) finish(s, why + (extra.empty() ? "; stopped" : "; " + extra));
}

void DeviceStage::poll_loop() {
  std::unique_lock<std::mutex> lk(mu_);
  auto next_idle = Clock::now();
  const auto idle_period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.idle_poll_interval_s));
  while (!quit_) {
    if (move_ && move_->sent) {
      poll_move(lk);
      next_idle = Clock::now() + idle_period;
      continue;
    }
    if (Clock::now() >= next_idle) {
      lk.unlock();
      idle_poll();
      lk.lock();
      next_idle = Clock::now() + idle_period;
      continue;
    }
    wake_.wait_until(lk, next_idle, [&] { return quit_ || (move_ && move_->sent); });
  }
}

bool DeviceStage::poll_move(std::unique_lock<std::mutex>& lk) {
  const std::uint64_t id = move_->id;
  const std::array<bool, 3> axes = move_->axes;
  const bool homing = move_->homing;
  const std::string command = move_->command;
  lk.unlock();
  MotionStatus st;
  std::string comm, after;
  bool settled = false;
  try {
    st = controller_->status(axes);
    if (st.fault.empty() && st.settled && !st.moving) {
      after = homing ? controller_->home_result() : controller_->error_after_move();
      settled = true;
    }
  } catch (const RuntimeFailure& e) {
    comm = e.what();
  }
  lk.lock();
  if (!move_ || move_->id != id) return false;
  if (comm.empty()) {
    position_ = st.position;
    device_moving_ = st.moving;
  } else {
    move_->comm_error = comm;
  }
  if (comm.empty() && !st.fault.empty()) {
    lk.unlock();
    end_with_halt(id, MoveStatus::stopped, "'" + command + "': " + st.fault);
    lk.lock();
    return true;
  }
  if (settled) {
    if (after.empty())
      finish(MoveStatus::done, st.warning);
    else
      finish(MoveStatus::stopped, "'" + command + "': " + after);
    return true;
  }
  if (Clock::now() >= move_->deadline) {
    const std::string why =
        "'" + command + "' did not settle within " + seconds(move_->timeout_s) + " (" +
        (move_->comm_error.empty() ? "the controller still reports motion" : "last error: " + move_->comm_error) + ")";
    lk.unlock();
    end_with_halt(id, MoveStatus::timed_out, why);
    lk.lock();
    return true;
  }
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.poll_interval_s));
  wake_.wait_for(lk, period, [&] { return quit_ || !move_ || move_->id != id; });
  return false;
}

void DeviceStage::idle_poll() {
  try {
    const MotionStatus st = controller_->status({false, false, false});
    std::lock_guard<std::mutex> lock(mu_);
    position_ = st.position;
    device_moving_ = st.moving;
  } catch (const RuntimeFailure&) {
    // Between moves a failed refresh keeps the last position; the next move or query says what is wrong.
  }
}

void DeviceStage::set_velocity(double um_s) {
  check_velocity(limits_, um_s);
  std::lock_guard<std::mutex> lock(mu_);
  velocity_um_s_ = um_s;
}

double DeviceStage::velocity() const {
  std::lock_guard<std::mutex> lock(mu_);
  return velocity_um_s_;
}

StagePosition DeviceStage::position() const {
  std::lock_guard<std::mutex> lock(mu_);
  return position_;
}

bool DeviceStage::moving() const {
  std::lock_guard<std::mutex> lock(mu_);
  return move_.has_value() || device_moving_;
}

StagePosition DeviceStage::read_position() {
  const StagePosition p = controller_->position();
  std::lock_guard<std::mutex> lock(mu_);
  position_ = p;
  return p;
}

}  // namespace multiscope::stage
