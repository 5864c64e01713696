// multiscope stage info|position|home|move|stop: one stage, driven directly
// through its driver (docs/devices.md). The stage is --stage URI, or the
// rig's stage.driver; its travel is the rig's, within the controller's.
// A target outside travel is bad input (exit 2); a device that fails, times
// out or refuses is a runtime failure (exit 1, one stderr line with the
// controller's code and its meaning).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <thread>

#include "commands.h"
#include "multiscope/common/error.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/stage/open_stage.h"
#include "multiscope/stage/simulated_stage.h"
#include "stop_signals.h"

namespace multiscope::cli {

namespace {

struct StageArgs {
  std::string action, stage, rig = "paper";
  std::optional<double> x_um, y_um, z_um;
  bool relative = false, json = false;
  double speed_um_s = 0, timeout_s = 0;
};

nlohmann::json position_json(const stage::StagePosition& p) { return {{"x", p.x_um}, {"y", p.y_um}, {"z", p.z_um}}; }

// Waits for a move's end, advancing a simulated stage's clock (it has no
// thread of its own) and stopping the stage on SIGINT / SIGTERM.
stage::MoveResult wait(stage::Stage& s, std::future<stage::MoveResult>& f) {
  const std::atomic<bool>& interrupted = install_stop_signals();
  auto* sim = dynamic_cast<stage::SimulatedStage*>(&s);
  const bool progress = isatty(STDERR_FILENO);
  auto next_report = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (f.wait_for(std::chrono::milliseconds(sim ? 0 : 20)) != std::future_status::ready) {
    if (interrupted) s.stop("stopped by a signal");
    if (sim) sim->advance(0.01);
    if (progress && std::chrono::steady_clock::now() > next_report) {
      const stage::StagePosition p = s.position();
      std::fprintf(stderr, "stage: moving, at (%.3f, %.3f, %.3f) um\n", p.x_um, p.y_um, p.z_um);
      next_report += std::chrono::seconds(1);
    }
  }
  return f.get();
}

void print_result(const stage::MoveResult& r, const StageArgs& a) {
  if (r.status != stage::MoveStatus::done)
    throw RuntimeFailure("stage " + a.action + ": " + stage::to_string(r.status) + ": " + r.reason);
  if (!r.reason.empty())
    std::fprintf(stderr, "multiscope: stage %s: warning: %s\n", a.action.c_str(), r.reason.c_str());
  if (a.json) {
    std::cout << nlohmann::json{{"result", "done"},
                                {"position_um", position_json(r.position)},
                                {"time_s", r.duration_s}}
                     .dump()
              << "\n";
    return;
  }
  std::printf("done at (%.3f, %.3f, %.3f) um after %.3f s\n", r.position.x_um, r.position.y_um, r.position.z_um,
              r.duration_s);
}

void info(stage::Stage& s, const stage::StageUri& uri, const StageArgs& a) {
  const auto* dev = dynamic_cast<stage::DeviceStage*>(&s);
  const stage::StageTravel& t = s.limits();
  nlohmann::json axes = nlohmann::json::object();
  const char* names[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    const std::string id = dev ? dev->info().axes[size_t(i)] : names[i];
    axes[names[i]] = id.empty() ? nlohmann::json(nullptr) : nlohmann::json(id);
  }
  const nlohmann::json j = {
      {"driver", uri.driver_name()},
      {"id", dev ? dev->info().id : std::string("simulated stage")},
      {"axes", axes},
      {"travel_um",
       {{"x", {t.x_min_um, t.x_max_um}}, {"y", {t.y_min_um, t.y_max_um}}, {"z", {t.z_min_um, t.z_max_um}}}},
      {"max_speed_um_s", t.max_speed_um_s}};
  if (a.json) {
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("%s stage: %s\n", uri.driver_name().c_str(), j["id"].get<std::string>().c_str());
  for (const char* n : names)
    std::printf("  %s: axis %s, travel [%g, %g] um\n", n,
                axes[n].is_null() ? "(none)" : axes[n].get<std::string>().c_str(), j["travel_um"][n][0].get<double>(),
                j["travel_um"][n][1].get<double>());
  std::printf("  speed limit %g um/s, velocity %g um/s\n", t.max_speed_um_s, s.velocity());
}

void move(stage::Stage& s, const StageArgs& a) {
  auto* dev = dynamic_cast<stage::DeviceStage*>(&s);
  const stage::StagePosition now = dev ? dev->read_position() : s.position();
  stage::MoveRequest r;
  auto axis = [&](const std::optional<double>& v, double at) {
    return a.relative ? at + v.value_or(0) : v.value_or(at);
  };
  r.target = {axis(a.x_um, now.x_um), axis(a.y_um, now.y_um), axis(a.z_um, now.z_um)};
  r.speed_um_s = a.speed_um_s;
  // No --timeout-s: the driver's own (from the distance and the speed).
  r.timeout_s = a.timeout_s > 0 ? a.timeout_s : std::numeric_limits<double>::infinity();
  stage::MoveRequest checked = r;
  if (checked.speed_um_s == 0) checked.speed_um_s = s.velocity();
  if (const std::string why = stage::refusal_reason(s.limits(), checked); !why.empty())
    throw InputError("stage move: " + why);
  auto f = s.move_to(r);
  print_result(wait(s, f), a);
}

void run_stage(const StageArgs& a) {
  if (!(a.speed_um_s >= 0) || !std::isfinite(a.speed_um_s))
    throw InputError("--speed-um-s: must be a non-negative number");
  if (!(a.timeout_s >= 0) || !std::isfinite(a.timeout_s)) throw InputError("--timeout-s: must be a positive number");
  if (a.action != "move" && (a.x_um || a.y_um || a.z_um || a.relative))
    throw InputError("stage " + a.action + ": --x-um, --y-um, --z-um and --relative are for move");
  const rig::RigConfig r = rig::load_rig(a.rig);
  const std::string uri_text = a.stage.empty() ? r.stage_driver : a.stage;
  const stage::StageUri uri = stage::parse_stage_uri(uri_text);
  std::unique_ptr<stage::Stage> s = stage::open_stage(uri_text, r.stage);
  if (a.action == "info") return info(*s, uri, a);
  if (a.action == "move") return move(*s, a);
  auto* dev = dynamic_cast<stage::DeviceStage*>(s.get());
  if (a.action == "position") {
    const stage::StagePosition p = dev ? dev->read_position() : s->position();
    if (a.json)
      std::cout << nlohmann::json{{"position_um", position_json(p)}}.dump() << "\n";
    else
      std::printf("(%.3f, %.3f, %.3f) um\n", p.x_um, p.y_um, p.z_um);
    return;
  }
  if (a.action == "home") {
    auto f = s->home();
    return print_result(wait(*s, f), a);
  }
  // stop
  if (dev) dev->halt("stop from the command line");
  const stage::StagePosition p = dev ? dev->read_position() : s->position();
  if (a.json)
    std::cout << nlohmann::json{{"result", "stopped"}, {"position_um", position_json(p)}}.dump() << "\n";
  else
    std::printf("stopped at (%.3f, %.3f, %.3f) um\n", p.x_um, p.y_um, p.z_um);
}

}  // namespace

void add_stage_command(CLI::App& app) {
  auto a = std::make_shared<StageArgs>();
  CLI::App* c = app.add_subcommand("stage", "Drive one stage directly: info, position, home, move, stop");
  c->add_option("action", a->action, "info, position, home, move or stop")
      ->required()
      ->check(CLI::IsMember({"info", "position", "home", "move", "stop"}));
  c->add_option("--stage", a->stage,
                "Stage URI: sim, pi-gcs:tcp://HOST[:PORT], pi-gcs:serial:///dev/ttyUSB0[?baud=N], "
                "zaber:serial:///dev/ttyUSB0?um_per_step=U, zaber:tcp://HOST:PORT?um_per_step=U "
                "(default: the rig's stage.driver)");
  c->add_option("--rig", a->rig, "Rig preset or file: the travel the stage keeps to (default paper)");
  c->add_option("--x-um", a->x_um, "move: x target (or offset with --relative) in um");
  c->add_option("--y-um", a->y_um, "move: y target (or offset with --relative) in um");
  c->add_option("--z-um", a->z_um, "move: z target (or offset with --relative) in um");
  c->add_flag("--relative", a->relative, "move: the targets are offsets from where the stage is");
  c->add_option("--speed-um-s", a->speed_um_s, "move: speed in um/s (default: the stage's velocity)");
  c->add_option("--timeout-s", a->timeout_s,
                "move: give up (and stop) after this long (default: from the distance and the speed, plus a margin)");
  c->add_flag("--json", a->json, "JSON output");
  c->callback([a] { run_stage(*a); });
}

}  // namespace multiscope::cli
