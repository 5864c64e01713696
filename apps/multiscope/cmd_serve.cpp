// multiscope serve: the three nodes (stage, vision, operator) and the web node
// (the operator page) as child processes on this machine, on the simulator:
// each is `multiscope node ...` or `multiscope web` started from this same
// executable, so they are the processes a lab would run on three machines.
// Prints their endpoints and the page's address, forwards what they print
// afterwards (the operator's events), stops them all on SIGINT or SIGTERM,
// and when one dies says so and stops the others.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "multiscope/common/error.h"
#include "stop_signals.h"

namespace multiscope::cli {

namespace {

struct ServeArgs {
  std::string rig = "paper", state_dir = ".multiscope", master, db, web_bind = "127.0.0.1:8080", record;
  std::vector<std::string> place;
  double fps = 30;
  bool json = false, no_web = false, gripper = false;
};

struct Child {
  std::string name;
  pid_t pid = -1;
  int out_fd = -1;
  std::string buffer;
  bool exited = false;
};

Child spawn(const std::string& name, const std::vector<std::string>& args) {
  int fds[2];
  if (pipe(fds) != 0) throw RuntimeFailure("serve: cannot make a pipe");
  Child c;
  c.name = name;
  c.pid = fork();
  if (c.pid < 0) throw RuntimeFailure("serve: cannot start the " + name + " node");
  if (c.pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    std::vector<std::string> copy = args;
    std::vector<char*> argv;
    std::string self = "/proc/self/exe";
    argv.push_back(self.data());
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(self.c_str(), argv.data());
    _exit(127);
  }
  close(fds[1]);
  c.out_fd = fds[0];
  return c;
}

// The next line the child prints, or nothing when it exits or the time is up.
std::optional<std::string> read_line(Child& c, std::chrono::milliseconds timeout, const std::atomic<bool>& stop) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto nl = c.buffer.find('\n');
    if (nl != std::string::npos) {
      std::string line = c.buffer.substr(0, nl);
      c.buffer.erase(0, nl + 1);
      return line;
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0 || stop) return std::nullopt;
    pollfd p{c.out_fd, POLLIN, 0};
    if (poll(&p, 1, int(std::min<long>(left.count(), 100))) <= 0) continue;
    char chunk[4096];
    const ssize_t n = read(c.out_fd, chunk, sizeof chunk);
    if (n <= 0) return std::nullopt;
    c.buffer.append(chunk, size_t(n));
  }
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("signal ") + strsignal(WTERMSIG(status));
  return "status " + std::to_string(status);
}

void stop_all(std::vector<Child>& children) {
  // The operator first, the stage last: nothing commands a stage that is gone.
  for (auto it = children.rbegin(); it != children.rend(); ++it)
    if (!it->exited) kill(it->pid, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  for (auto& c : children) {
    while (!c.exited) {
      int status = 0;
      if (waitpid(c.pid, &status, WNOHANG) == c.pid) {
        c.exited = true;
        break;
      }
      if (std::chrono::steady_clock::now() > deadline) {
        std::fprintf(stderr, "multiscope serve: the %s node did not stop; killing it\n", c.name.c_str());
        kill(c.pid, SIGKILL);
        waitpid(c.pid, &status, 0);
        c.exited = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (c.out_fd >= 0) close(c.out_fd), c.out_fd = -1;
  }
}

nlohmann::json start_node(std::vector<Child>& children, const std::string& name, const std::vector<std::string>& args,
                          const std::atomic<bool>& stop) {
  children.push_back(spawn(name, args));
  Child& c = children.back();
  const auto line = read_line(c, std::chrono::seconds(120), stop);
  if (!line) {
    stop_all(children);
    throw RuntimeFailure("serve: the " + name + " node did not start (see its messages above)");
  }
  try {
    nlohmann::json j = nlohmann::json::parse(*line);
    j["pid"] = c.pid;
    return j;
  } catch (const nlohmann::json::exception&) {
    stop_all(children);
    throw RuntimeFailure("serve: the " + name + " node printed '" + *line + "' instead of its endpoints");
  }
}

// The web node as a client of the nodes just started.
std::vector<std::string> web_args(const ServeArgs& a, const nlohmann::json& stage, const nlohmann::json& vision,
                                  const nlohmann::json& op, const std::string& stage_state) {
  std::vector<std::string> args = {"web",
                                   "--rig",
                                   a.rig,
                                   "--bind",
                                   a.web_bind,
                                   "--stage",
                                   stage.at("commands").get<std::string>(),
                                   "--stage-telemetry",
                                   stage.at("telemetry").get<std::string>(),
                                   "--vision",
                                   vision.at("commands").get<std::string>(),
                                   "--vision-telemetry",
                                   vision.at("telemetry").get<std::string>(),
                                   "--keys-state",
                                   stage_state,
                                   "--operator",
                                   op.at("commands").get<std::string>(),
                                   "--json"};
  if (!a.db.empty()) args.insert(args.end(), {"--parts", a.db});
  return args;
}

struct NodeEndpoints {
  nlohmann::json stage, vision, op, web;
};

std::vector<std::string> vision_args(const ServeArgs& a, const nlohmann::json& stage, const std::string& stage_state,
                                     const std::string& vision_state) {
  std::vector<std::string> args = {"node",
                                   "vision",
                                   "--rig",
                                   a.rig,
                                   "--state",
                                   vision_state,
                                   "--stage-state",
                                   stage_state,
                                   "--stage",
                                   stage.at("commands").get<std::string>(),
                                   "--stage-telemetry",
                                   stage.at("telemetry").get<std::string>(),
                                   "--fps",
                                   std::to_string(a.fps),
                                   "--json"};
  if (!a.db.empty()) args.insert(args.end(), {"--db", a.db});
  if (!a.record.empty()) args.insert(args.end(), {"--record", a.record});
  for (const auto& p : a.place) args.insert(args.end(), {"--place", p});
  if (a.gripper) args.push_back("--gripper");
  return args;
}

// The stage node: with the simulated gripper, it keeps the world the parts of --place lie in.
std::vector<std::string> stage_args(const ServeArgs& a, const std::string& stage_state) {
  std::vector<std::string> args = {"node", "stage", "--rig", a.rig, "--state", stage_state, "--json"};
  if (!a.gripper) return args;
  args.push_back("--gripper");
  for (const auto& p : a.place) args.insert(args.end(), {"--place", p});
  return args;
}

// The operator page's gamepad when the page runs, else a master that never moves anything.
std::string master_of(const ServeArgs& a) {
  if (!a.master.empty()) return a.master;
  return a.no_web ? "idle" : "page";
}

NodeEndpoints start_all(const ServeArgs& a, std::vector<Child>& children, const std::atomic<bool>& stop) {
  const std::string stage_state = (std::filesystem::path(a.state_dir) / "stage").string();
  const std::string vision_state = (std::filesystem::path(a.state_dir) / "vision").string();
  NodeEndpoints e;
  // The stage node first: with a rig without keys it makes the keys the others use.
  e.stage = start_node(children, "stage", stage_args(a, stage_state), stop);
  e.vision = start_node(children, "vision", vision_args(a, e.stage, stage_state, vision_state), stop);
  e.op = start_node(children, "operator",
                    {"node", "operator", "--rig", a.rig, "--stage-state", stage_state, "--stage",
                     e.stage.at("commands").get<std::string>(), "--vision", e.vision.at("commands").get<std::string>(),
                     "--master", master_of(a), "--json"},
                    stop);
  if (!a.no_web) e.web = start_node(children, "web", web_args(a, e.stage, e.vision, e.op, stage_state), stop);
  return e;
}

void print_endpoints(const ServeArgs& a, const NodeEndpoints& e) {
  if (a.json) {
    nlohmann::json all{{"stage", e.stage}, {"vision", e.vision}, {"operator", e.op}, {"state_dir", a.state_dir}};
    if (!a.no_web) all["web"] = e.web;
    std::cout << all.dump() << std::endl;
    return;
  }
  const auto text = [](const nlohmann::json& j, const char* key) { return j.at(key).get<std::string>(); };
  std::printf("multiscope serve (rig %s, state %s)\n", a.rig.c_str(), a.state_dir.c_str());
  std::printf("  stage     commands %s  telemetry %s  (pid %d)\n", text(e.stage, "commands").c_str(),
              text(e.stage, "telemetry").c_str(), e.stage.at("pid").get<int>());
  std::printf("  vision    commands %s  telemetry %s  (pid %d)\n", text(e.vision, "commands").c_str(),
              text(e.vision, "telemetry").c_str(), e.vision.at("pid").get<int>());
  std::printf("  operator  commands %s  master %s  (pid %d)\n", text(e.op, "commands").c_str(),
              text(e.op, "master").c_str(), e.op.at("pid").get<int>());
  if (!a.no_web)
    std::printf("  web       the operator page: open %s  (pid %d)\n", text(e.web, "url").c_str(),
                e.web.at("pid").get<int>());
  std::printf("  stop with Ctrl-C\n");
  std::fflush(stdout);
}

// Passes on what the nodes print until a stop signal or until one dies; returns how many died.
int supervise(std::vector<Child>& children, const std::atomic<bool>& stop) {
  int died = 0;
  while (!stop && !died) {
    std::vector<pollfd> fds;
    for (auto& c : children) fds.push_back({c.out_fd, POLLIN, 0});
    if (poll(fds.data(), fds.size(), 50) > 0) {
      for (size_t i = 0; i < children.size(); ++i) {
        if (!(fds[i].revents & (POLLIN | POLLHUP))) continue;
        char chunk[4096];
        const ssize_t n = read(children[i].out_fd, chunk, sizeof chunk);
        if (n > 0) {  // what the nodes print later (the operator's events), passed on
          std::fwrite(chunk, 1, size_t(n), stdout);
          std::fflush(stdout);
        }
      }
    }
    for (auto& c : children) {
      int status = 0;
      if (!c.exited && waitpid(c.pid, &status, WNOHANG) == c.pid) {
        c.exited = true;
        std::fprintf(stderr, "multiscope serve: the %s node (pid %d) died: %s; stopping the others\n", c.name.c_str(),
                     int(c.pid), describe_status(status).c_str());
        ++died;
      }
    }
  }
  return died;
}

void run_serve(const ServeArgs& a) {
  const std::atomic<bool>& stop = install_stop_signals();
  std::vector<Child> children;
  print_endpoints(a, start_all(a, children, stop));
  const int died = supervise(children, stop);
  stop_all(children);
  if (died) {
    std::fflush(stdout);
    std::exit(1);
  }
  std::fprintf(stderr, "multiscope serve: stopped all nodes\n");
}
}  // namespace

void add_serve_command(CLI::App& app) {
  auto a = std::make_shared<ServeArgs>();
  CLI::App* c = app.add_subcommand(
      "serve", "Start the stage, vision and operator nodes and the operator page on this machine (simulator)");
  c->add_option("--rig", a->rig, "paper, realistic or a rig JSON file (default paper)");
  c->add_option("--state", a->state_dir, "Folder for the nodes' state and keys (default .multiscope)");
  c->add_option(
      "--master", a->master,
      "The operator's master: page (the operator page's gamepad), idle, keyboard or script:FILE (default page; "
      "idle with --no-web)");
  c->add_option("--db", a->db, "Parts database (default: the rig's parts_db)");
  c->add_option("--place", a->place, "Simulator: an IC at x,y,angle on the plate (repeatable; default 700,450,15)");
  c->add_option("--fps", a->fps, "Camera rate (default 30)")->check(CLI::Range(0.1, 1000.0));
  c->add_flag("--gripper", a->gripper, "Simulator: the gripper on the simulated manipulator, gripping the ICs");
  c->add_option("--web-bind", a->web_bind, "HOST:PORT of the operator page (default 127.0.0.1:8080; port 0: any free)");
  c->add_flag("--no-web", a->no_web, "Do not start the web node");
  c->add_option("--record", a->record, "The vision node records into this directory (docs/record.md)");
  c->add_flag("--json", a->json, "Print the endpoints as one JSON object");
  c->callback([a] { run_serve(*a); });
}

}  // namespace multiscope::cli
