#pragma once
// A TCP proxy on loopback that makes a link bad, for the fault tests: every
// byte is held `delay` before it is passed on, and every `cut_every` all its
// connections are closed at once (what was in flight is lost, as when a
// cable is pulled; the peers' ZeroMQ sockets then reconnect through it). It
// knows nothing of ZeroMQ or CURVE: it is the network, not a peer.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <deque>
#include <string>
#include <thread>
#include <vector>

#include "common/loopback.h"

namespace multiscope::testing {

class LossyProxy {
 public:
  using Clock = std::chrono::steady_clock;
  LossyProxy(int upstream_port, std::chrono::milliseconds delay, std::chrono::milliseconds cut_every)
      : upstream_port_(upstream_port), delay_(delay), cut_every_(cut_every) {
    listen_fd_ = listen_loopback(16, port_);
    thread_ = std::thread([this] { loop(); });
  }
  ~LossyProxy() {
    quit_ = true;
    thread_.join();
    for (Pair& p : pairs_) close_pair(p);
    ::close(listen_fd_);
  }
  LossyProxy(const LossyProxy&) = delete;
  LossyProxy& operator=(const LossyProxy&) = delete;

  int port() const { return port_; }
  std::string endpoint() const { return "tcp://127.0.0.1:" + std::to_string(port_); }
  long cuts() const { return cuts_; }
  long connections() const { return connections_; }

 private:
  struct Chunk {
    Clock::time_point due;
    std::string bytes;
  };
  struct Side {
    int fd = -1;
    std::deque<Chunk> out;  // bytes to write to fd once due
  };
  struct Pair {
    Side down, up;  // the client's connection, the server's
  };

  static int connect_upstream(int port) { return connect_loopback(port); }
  static void close_pair(Pair& p) {
    if (p.down.fd >= 0) ::close(p.down.fd);
    if (p.up.fd >= 0) ::close(p.up.fd);
    p.down.fd = p.up.fd = -1;
  }
  // Reads what `from` has for `to`; false when `from` closed.
  bool pump(Side& from, Side& to) {
    char buf[65536];
    const ssize_t n = ::recv(from.fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) return false;
    if (n > 0) to.out.push_back({Clock::now() + delay_, std::string(buf, size_t(n))});
    return true;
  }
  // Writes what is due; false when the peer is gone.
  static bool flush(Side& s) {
    while (!s.out.empty() && s.out.front().due <= Clock::now()) {
      std::string& b = s.out.front().bytes;
      const ssize_t n = ::send(s.fd, b.data(), b.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK;
      b.erase(0, size_t(n));
      if (!b.empty()) return true;
      s.out.pop_front();
    }
    return true;
  }
  void loop() {
    auto next_cut = Clock::now() + cut_every_;
    while (!quit_) {
      std::vector<pollfd> fds{{listen_fd_, POLLIN, 0}};
      for (Pair& p : pairs_) {
        fds.push_back({p.down.fd, POLLIN, 0});
        fds.push_back({p.up.fd, POLLIN, 0});
      }
      const size_t polled = pairs_.size();
      ::poll(fds.data(), fds.size(), 1);
      if (fds[0].revents & POLLIN) {
        const int c = ::accept(listen_fd_, nullptr, nullptr);
        const int u = c >= 0 ? connect_upstream(upstream_port_) : -1;
        if (u >= 0) {
          pairs_.push_back({{c, {}}, {u, {}}});
          ++connections_;
        } else if (c >= 0) {
          ::close(c);
        }
      }
      for (size_t i = 0; i < polled; ++i) {
        Pair& p = pairs_[i];
        const short down = fds[1 + 2 * i].revents;
        const short up = fds[2 + 2 * i].revents;
        bool alive = true;
        if (down & (POLLIN | POLLHUP | POLLERR)) alive = pump(p.down, p.up) && alive;
        if (up & (POLLIN | POLLHUP | POLLERR)) alive = pump(p.up, p.down) && alive;
        alive = flush(p.up) && flush(p.down) && alive;
        if (!alive) close_pair(p);
      }
      if (cut_every_.count() > 0 && Clock::now() >= next_cut) {
        for (Pair& p : pairs_) close_pair(p);
        ++cuts_;
        next_cut = Clock::now() + cut_every_;
      }
      std::erase_if(pairs_, [](const Pair& p) { return p.down.fd < 0; });
    }
  }

  int upstream_port_;
  std::chrono::milliseconds delay_, cut_every_;
  int listen_fd_ = -1, port_ = 0;
  std::vector<Pair> pairs_;
  std::atomic<bool> quit_{false};
  std::atomic<long> cuts_{0}, connections_{0};
  std::thread thread_;
};

}  // namespace multiscope::testing
