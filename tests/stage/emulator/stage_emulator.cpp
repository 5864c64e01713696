// stage-emulator: a PI GCS 2.0 or Zaber ASCII controller as a real process,
// on a pseudo-terminal (openpty; --link makes a stable path to it) and on
// TCP (127.0.0.1), for the drivers' tests and for trying the CLI by hand.
// It prints one JSON line ({"pty", "link", "tcp_port"}) and then serves.
//
// Faults, from the command line (--fault NAME[=VALUE]) or as lines on stdin
// (NAME [VALUE]; `status` prints the state as JSON, `clear` removes every
// fault; each line is answered with one JSON line):
//   no-reply [on|off]      answer nothing
//   garbage N              the next N replies are junk
//   error N                PI: the next move is refused with error N
//   late-error N           PI: the next move runs, then error N is set
//   reject REASON          Zaber: the next move is rejected (RJ REASON)
//   fault FLAG             Zaber: the next move stalls half-way with FLAG
//   busy-forever           the next move never settles
//   disconnect-mid-move    the next move drops the connection half-way
//                          (TCP: the socket closes; pty: a new pty behind --link)
//   slow-settle S          the next move takes S seconds to settle
// It exits when stdin ends (unless --no-control) or on SIGTERM.
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pi_gcs_emulator.h"
#include "zaber_emulator.h"

namespace em = multiscope::emulator;

namespace {

struct Pty {
  int master = -1, slave = -1;
  std::string name;
};

Pty open_pty(const std::string& link) {
  Pty p;
  char name[256];
  if (openpty(&p.master, &p.slave, name, nullptr, nullptr) != 0) {
    std::perror("stage-emulator: openpty");
    std::exit(1);
  }
  termios t{};
  tcgetattr(p.slave, &t);
  cfmakeraw(&t);  // no echo, no line editing, before any client opens it
  tcsetattr(p.slave, TCSANOW, &t);
  fcntl(p.master, F_SETFL, fcntl(p.master, F_GETFL) | O_NONBLOCK);
  p.name = name;
  if (!link.empty()) {
    const std::string tmp = link + ".new";
    unlink(tmp.c_str());
    if (symlink(name, tmp.c_str()) != 0 || rename(tmp.c_str(), link.c_str()) != 0) {
      std::perror("stage-emulator: --link");
      std::exit(1);
    }
  }
  return p;
}

int listen_tcp(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(uint16_t(port));
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || listen(fd, 4) != 0) {
    std::perror("stage-emulator: tcp");
    std::exit(1);
  }
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return fd;
}

int bound_port(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

void write_all(int fd, const std::string& s) {
  size_t off = 0;
  for (int tries = 0; off < s.size() && tries < 1000; ++tries) {
    const ssize_t n = write(fd, s.data() + off, s.size() - off);
    if (n > 0)
      off += size_t(n);
    else if (n < 0 && errno != EAGAIN && errno != EINTR)
      return;
    else
      usleep(1000);
  }
}

// A fault by name; "" when it was applied, else why not.
std::string apply(em::Faults& f, const std::string& name, const std::string& value) {
  auto number = [&](double& out) {
    char* end = nullptr;
    out = std::strtod(value.c_str(), &end);
    return !value.empty() && *end == 0;
  };
  double v = 0;
  if (name == "no-reply") {
    f.no_reply = value != "off";
  } else if (name == "garbage") {
    if (!number(v)) return "garbage needs a count";
    f.garbage = int(v);
  } else if (name == "error" || name == "late-error") {
    if (!number(v)) return name + " needs an error code";
    (name == "error" ? f.reject_error : f.late_error) = int(v);
  } else if (name == "reject") {
    if (value.empty()) return "reject needs a reason";
    f.reject_reason = value;
  } else if (name == "fault") {
    if (value.size() != 2 || value[0] != 'F') return "fault needs a flag such as FS";
    f.fault_flag = value;
  } else if (name == "busy-forever") {
    f.busy_forever = value != "off";
  } else if (name == "disconnect-mid-move") {
    f.disconnect_mid_move = value != "off";
  } else if (name == "slow-settle") {
    if (!number(v)) return "slow-settle needs seconds";
    f.slow_settle_s = v;
  } else if (name == "clear") {
    f = em::Faults{};
  } else {
    return "unknown fault '" + name + "'";
  }
  return "";
}

struct Options {
  std::string protocol, link;
  int tcp_port = 0;
  bool control = true;
  em::PiConfig pi;
  em::ZaberConfig zaber;
  std::vector<std::pair<std::string, std::string>> faults;
};

Options parse_args(int argc, char** argv) {
  Options o;
  bool referenced = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "stage-emulator: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--protocol") {
      o.protocol = next();
    } else if (a == "--link") {
      o.link = next();
    } else if (a == "--tcp-port") {
      o.tcp_port = std::atoi(next().c_str());
    } else if (a == "--referenced") {
      referenced = true;
    } else if (a == "--no-control") {
      o.control = false;
    } else if (a == "--settle-s") {
      o.pi.settle_s = o.zaber.settle_s = std::atof(next().c_str());
    } else if (a == "--axes") {
      o.pi.axes = o.zaber.axes = std::atoi(next().c_str());
    } else if (a == "--devices") {
      o.zaber.devices = std::atoi(next().c_str());
    } else if (a == "--fault") {
      const std::string f = next();
      const auto eq = f.find('=');
      o.faults.emplace_back(f.substr(0, eq), eq == std::string::npos ? "" : f.substr(eq + 1));
    } else {
      std::fprintf(stderr,
                   "usage: stage-emulator --protocol pi-gcs|zaber [--link PATH] [--tcp-port N] [--referenced]\n"
                   "       [--settle-s S] [--axes N] [--devices N] [--no-control] [--fault NAME[=VALUE]]...\n");
      std::exit(2);
    }
  }
  o.pi.referenced = o.zaber.referenced = referenced;
  return o;
}

// The emulated controller on its pty and its TCP port, and the control channel.
class Server {
 public:
  Server(const Options& o, std::unique_ptr<em::ProtocolEmulator> emu)
      : o_(o), emu_(std::move(emu)), pty_(open_pty(o.link)), listener_(listen_tcp(o.tcp_port)) {
    std::cout << nlohmann::json{{"protocol", o.protocol},
                                {"pty", pty_.name},
                                {"link", o.link},
                                {"tcp_port", bound_port(listener_)}}
                     .dump()
              << std::endl;
  }
  // Serves until stdin ends or says quit.
  void serve() {
    while (turn()) {
      emu_->tick(now());
      if (const std::string alerts = emu_->take_alerts(); !alerts.empty()) {
        write_all(pty_.master, alerts);
        for (const auto& [fd, pending] : clients_) write_all(fd, alerts);
      }
      if (emu_->take_disconnect()) cable_pull();
    }
  }

 private:
  double now() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

  // One poll of every descriptor; false when the control channel ended.
  bool turn() {
    std::vector<pollfd> fds;
    if (o_.control) fds.push_back({STDIN_FILENO, POLLIN, 0});
    fds.push_back({pty_.master, POLLIN, 0});
    fds.push_back({listener_, POLLIN, 0});
    for (const auto& [fd, pending] : clients_) fds.push_back({fd, POLLIN, 0});
    poll(fds.data(), nfds_t(fds.size()), 2);
    std::vector<int> dropped;
    for (const pollfd& p : fds) {
      if (!(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      if (p.fd == listener_) {
        const int c = accept4(listener_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (c >= 0) clients_[c], ++connections_;
        continue;
      }
      char buf[4096];
      const ssize_t n = read(p.fd, buf, sizeof buf);
      if (p.fd == STDIN_FILENO) {
        if (n <= 0 || !control(std::string(buf, size_t(n)))) return false;  // the test (or the shell) went away
        continue;
      }
      if (n <= 0) {
        if (p.fd != pty_.master) dropped.push_back(p.fd);
        continue;
      }
      std::string& pending = p.fd == pty_.master ? pty_pending_ : clients_[p.fd];
      pending.append(buf, size_t(n));
      const std::string out = emu_->feed(pending, now());
      if (!out.empty()) write_all(p.fd, out);
    }
    for (int fd : dropped) close(fd), clients_.erase(fd);
    return true;
  }

  // Control lines; false on quit.
  bool control(const std::string& bytes) {
    control_pending_ += bytes;
    for (auto nl = control_pending_.find('\n'); nl != std::string::npos; nl = control_pending_.find('\n')) {
      const std::string line = control_pending_.substr(0, nl);
      control_pending_.erase(0, nl + 1);
      const auto sp = line.find(' ');
      const std::string name = line.substr(0, sp), value = sp == std::string::npos ? "" : line.substr(sp + 1);
      nlohmann::json reply;
      if (name == "quit") return false;
      if (name == "status") {
        reply = emu_->status(now());
        reply["connections"] = connections_;
        reply["disconnects"] = disconnects_;
        reply["pty"] = pty_.name;
      } else if (const std::string why = apply(emu_->faults(), name, value); why.empty()) {
        reply = {{"ok", true}};
      } else {
        reply = {{"ok", false}, {"error", why}};
      }
      std::cout << reply.dump() << std::endl;
    }
    return true;
  }

  // The cable is pulled: every TCP client is cut, and the pty goes and comes
  // back as a new one behind the same link (as a USB adapter does).
  void cable_pull() {
    ++disconnects_;
    for (const auto& [fd, pending] : clients_) close(fd);
    clients_.clear();
    close(pty_.master);
    close(pty_.slave);
    pty_pending_.clear();
    pty_ = open_pty(o_.link);
  }

  Options o_;
  std::unique_ptr<em::ProtocolEmulator> emu_;
  Pty pty_;
  int listener_;
  const std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  std::map<int, std::string> clients_;  // TCP fd -> unread input
  std::string pty_pending_, control_pending_;
  long connections_ = 0, disconnects_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  signal(SIGPIPE, SIG_IGN);
  const Options o = parse_args(argc, argv);
  std::unique_ptr<em::ProtocolEmulator> emu;
  if (o.protocol == "pi-gcs") {
    emu = std::make_unique<em::PiGcsEmulator>(o.pi);
  } else if (o.protocol == "zaber") {
    emu = std::make_unique<em::ZaberEmulator>(o.zaber);
  } else {
    std::fprintf(stderr, "stage-emulator: --protocol pi-gcs or zaber\n");
    return 2;
  }
  for (const auto& [name, value] : o.faults)
    if (const std::string why = apply(emu->faults(), name, value); !why.empty()) {
      std::fprintf(stderr, "stage-emulator: --fault %s: %s\n", name.c_str(), why.c_str());
      return 2;
    }
  Server(o, std::move(emu)).serve();
  // The link goes with the pty: a client must not reopen a dead pty's
  // number, which the kernel may give to another program's pty.
  if (!o.link.empty()) unlink(o.link.c_str());
  return 0;
}
