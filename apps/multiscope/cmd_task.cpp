// multiscope task center|focus: a network client that asks the vision node
// to run the selective field of view or autofocus for a part, waits for the
// end and prints the result (center: the keys `experiment servo` prints per
// run; focus: z, the error against the simulator's truth, frames, time).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <thread>

#include "commands.h"
#include "multiscope/common/error.h"
#include "multiscope/net/request_client.h"
#include "multiscope/nodes/endpoints.h"
#include "multiscope/nodes/node_security.h"
#include "multiscope/rig/rig_config.h"
#include "pose_text.h"

namespace multiscope::cli {

namespace {
namespace pb = net::pb;

struct TaskArgs {
  std::string part, rig = "paper", vision, stage_state = ".multiscope/stage";
  double tolerance_px = 0.5, timeout_s = 60;
  std::string to, to_site;  // assemble: the goal
  bool json = false;
};

net::RequestClientOptions vision_client(const TaskArgs& a, const std::string& name) {
  const rig::RigConfig r = rig::load_rig(a.rig);
  const nodes::ClientSecurity keys = nodes::client_security(r.network.security, a.stage_state);
  net::RequestClientOptions o;
  o.endpoint = nodes::local_connect_endpoint(a.vision.empty() ? r.network.vision : a.vision);
  o.client_name = name;
  o.curve = true;
  o.client_keys = keys.client_keys;
  o.server_public_z85 = keys.server_public_z85;
  o.timeout = std::chrono::milliseconds(2000);
  o.attempts = 3;
  return o;
}

// Starts the task `e` asks for on the vision node and polls until it ends.
// A request the node refuses as bad (an unknown part) is an InputError.
pb::TaskStatus run_task(const TaskArgs& a, const std::string& name, const pb::Envelope& e,
                        const std::function<void(const pb::TaskStatus&)>& progress = {}) {
  const net::RequestClientOptions o = vision_client(a, name);
  zmq::context_t context(1);
  net::RequestClient client(context, o);
  const pb::Reply started = net::require_reply(client.request(e), o);
  if (!started.ok()) net::throw_reply_error(started, "vision node " + o.endpoint);
  const std::string task_id = started.task().task_id();
  // The task ends on the node within its timeout; the margin covers a busy machine.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(a.timeout_s + 60);
  pb::TaskStatus s = started.task();
  while (s.state() == pb::TASK_RUNNING) {
    if (std::chrono::steady_clock::now() > deadline)
      throw RuntimeFailure("vision node " + o.endpoint + ": task " + task_id + " still running past its timeout");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    pb::Envelope q;
    q.mutable_get_task_status()->set_task_id(task_id);
    const pb::Reply r2 = net::require_reply(client.request(q), o);
    if (!r2.ok()) net::throw_reply_error(r2, "vision node " + o.endpoint);
    s = r2.task();
    if (progress) progress(s);
  }
  return s;
}

[[noreturn]] void task_failed(const std::string& what, const TaskArgs& a, const pb::TaskStatus& s) {
  std::fprintf(stderr, "multiscope: task %s %s: %s: %s\n", what.c_str(), a.part.c_str(),
               pb::TaskState_Name(s.state()).c_str(), s.reason().c_str());
  std::exit(1);
}

void run_center(const TaskArgs& a) {
  pb::Envelope e;
  pb::CenterTarget* c = e.mutable_center_target();
  c->set_part(a.part);
  c->set_tolerance_px(a.tolerance_px);
  c->set_timeout_s(a.timeout_s);
  const pb::TaskStatus s = run_task(a, "task-center", e);
  const bool ok = s.state() == pb::TASK_SUCCEEDED;
  if (a.json) {
    nlohmann::json j{{"part", s.part()},
                     {"task_id", s.task_id()},
                     {"succeeded", ok},
                     {"time_s", s.time_s()},
                     {"residual_px", s.residual_px()},
                     {"residual_um", s.residual_um()},
                     {"frames", s.frames()},
                     {"state", pb::TaskState_Name(s.state())}};
    if (!ok) j["reason"] = s.reason();
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("part %s: %s after %.2f s (%d frames), residual %.4f px / %.4f um\n", s.part().c_str(),
                ok ? "centred" : "NOT centred", s.time_s(), s.frames(), s.residual_px(), s.residual_um());
    std::fflush(stdout);
  }
  if (!ok) task_failed("center", a, s);
}

void run_focus_task(const TaskArgs& a) {
  pb::Envelope e;
  pb::FocusTarget* f = e.mutable_focus_target();
  f->set_part(a.part);
  f->set_timeout_s(a.timeout_s);
  const pb::TaskStatus s = run_task(a, "task-focus", e);
  const bool ok = s.state() == pb::TASK_SUCCEEDED;
  if (a.json) {
    nlohmann::json j{{"part", s.part()},
                     {"task_id", s.task_id()},
                     {"succeeded", ok},
                     {"z_um", s.z_um()},
                     {"error_um", s.truth_known() ? nlohmann::json(s.error_um()) : nlohmann::json(nullptr)},
                     {"frames", s.frames()},
                     {"time_s", s.time_s()},
                     {"state", pb::TaskState_Name(s.state())}};
    if (!ok) j["reason"] = s.reason();
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("part %s: %s at z %.2f um after %.2f s (%d frames)", s.part().c_str(), ok ? "in focus" : "NOT focused",
                s.z_um(), s.time_s(), s.frames());
    if (s.truth_known()) std::printf(", %+.2f um from the truth", s.error_um());
    std::printf("\n");
    std::fflush(stdout);
  }
  if (!ok) task_failed("focus", a, s);
}

void run_assemble(const TaskArgs& a) {
  pb::Envelope e;
  pb::AssembleTarget* t = e.mutable_assemble_target();
  t->set_part(a.part);
  t->set_timeout_s(a.timeout_s);
  if (!a.to_site.empty()) {
    t->set_site(a.to_site);
  } else {
    const cv::Point3d goal = parse_pose_text(a.to, "--to");
    t->set_x_um(goal.x), t->set_y_um(goal.y), t->set_angle_deg(goal.z);
  }
  std::string leg;  // progress: each leg as it starts, on stderr
  const pb::TaskStatus s = run_task(a, "task-assemble", e, [&](const pb::TaskStatus& now) {
    if (now.leg() == leg) return;
    leg = now.leg();
    std::fprintf(stderr, "assemble %s: %s (%.1f s)\n", a.part.c_str(), leg.c_str(), now.time_s());
  });
  const bool ok = s.state() == pb::TASK_SUCCEEDED;
  const auto measured = [](double v) { return v >= 0 ? nlohmann::json(v) : nlohmann::json(nullptr); };
  if (a.json) {
    nlohmann::json legs = nlohmann::json::array();
    for (const pb::AssemblyLeg& l : s.legs()) {
      nlohmann::json j{{"name", l.name()}, {"time_s", l.time_s()}, {"ok", l.ok()}};
      if (!l.ok()) j["why"] = l.why();
      legs.push_back(j);
    }
    nlohmann::json j{{"part", s.part()},
                     {"task_id", s.task_id()},
                     {"succeeded", ok},
                     {"goal", {s.goal_x_um(), s.goal_y_um(), s.goal_angle_deg()}},
                     {"placement_error_um", ok ? measured(s.placement_error_um()) : nlohmann::json(nullptr)},
                     {"angle_error_deg", ok ? measured(s.angle_error_deg()) : nlohmann::json(nullptr)},
                     {"truth_error_um", s.truth_known() ? nlohmann::json(s.truth_error_um()) : nlohmann::json(nullptr)},
                     {"truth_angle_error_deg",
                      s.truth_known() ? nlohmann::json(s.truth_angle_error_deg()) : nlohmann::json(nullptr)},
                     {"replacements", s.replacements()},
                     {"time_s", s.time_s()},
                     {"frames", s.frames()},
                     {"legs", legs},
                     {"state", pb::TaskState_Name(s.state())}};
    if (!ok) j["reason"] = s.reason();
    std::cout << j.dump() << std::endl;
  } else {
    std::printf("part %s: %s at (%.1f, %.1f) um, %.2f deg after %.1f s (%d frames)", s.part().c_str(),
                ok ? "placed" : "NOT placed", s.goal_x_um(), s.goal_y_um(), s.goal_angle_deg(), s.time_s(), s.frames());
    if (ok) std::printf(", %.2f um and %.3f deg off by vision", s.placement_error_um(), s.angle_error_deg());
    if (s.truth_known())
      std::printf(", %.2f um and %.3f deg by the truth", s.truth_error_um(), s.truth_angle_error_deg());
    std::printf("\n");
    for (const pb::AssemblyLeg& l : s.legs())
      std::printf("  %-10s %6.2f s  %s%s\n", l.name().c_str(), l.time_s(), l.ok() ? "ok" : "FAILED: ", l.why().c_str());
    std::fflush(stdout);
  }
  if (!ok) task_failed("assemble", a, s);
}

// The options every task takes.
void add_common(CLI::App* c, TaskArgs& a) {
  c->add_option("--part", a.part, "The part's name in the parts database")->required();
  c->add_option("--rig", a.rig, "paper, realistic or a rig JSON file: endpoints and keys (default paper)");
  c->add_option("--vision", a.vision, "The vision node's command endpoint (default: the rig's)");
  c->add_option("--stage-state", a.stage_state,
                "The stage node's state folder, where a rig without keys finds them (default .multiscope/stage)");
  c->add_option("--timeout-s", a.timeout_s, "Give up after (default 60)")->check(CLI::PositiveNumber);
  c->add_flag("--json", a.json, "Print one JSON object");
}
}  // namespace

void add_task_command(CLI::App& app) {
  auto a = std::make_shared<TaskArgs>();
  CLI::App* t = app.add_subcommand("task", "Run a task through the nodes (docs/net.md)");
  t->require_subcommand(1);
  CLI::App* c =
      t->add_subcommand("center", "Selective field of view: centre a part in the high zoom through the vision node");
  add_common(c, *a);
  c->add_option("--tolerance-px", a->tolerance_px, "Residual in the high zoom (default 0.5)")
      ->check(CLI::PositiveNumber);
  c->callback([a] { run_center(*a); });
  CLI::App* f = t->add_subcommand(
      "focus", "Autofocus: bring a part's top into the high zoom's focus on the stage's z through the vision node");
  add_common(f, *a);
  f->callback([a] { run_focus_task(*a); });
  CLI::App* as = t->add_subcommand(
      "assemble", "Pick a part with the gripper and place it at a goal on the plate through the vision node");
  add_common(as, *a);
  as->get_option("--timeout-s")->description("Give up after (default 300)");
  as->preparse_callback([a](size_t) { a->timeout_s = 300; });
  CLI::Option* to = as->add_option("--to", a->to, "The goal: X_UM,Y_UM,ANGLE_DEG in plate coordinates");
  CLI::Option* site = as->add_option("--to-site", a->to_site, "The goal: a site of the rig (rig sites)");
  to->excludes(site);
  as->callback([a] {
    if (a->to.empty() && a->to_site.empty())
      throw InputError("task assemble: give the goal, --to X,Y,ANGLE or --to-site NAME");
    run_assemble(*a);
  });
}

}  // namespace multiscope::cli
