#include "multiscope/stage/port.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "multiscope/common/error.h"
#include "multiscope/stage/serial_ports.h"

namespace multiscope::stage {

namespace {

constexpr double kFirstBackoffS = 0.05, kMaxBackoffS = 2.0;

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g s", s);
  return b;
}

// A connected, non-blocking TCP socket, or a RuntimeFailure naming the address.
int connect_tcp(const PortAddress& a, double timeout_s) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const int gai = getaddrinfo(a.host.c_str(), std::to_string(a.port).c_str(), &hints, &found);
  if (gai != 0) throw RuntimeFailure(a.describe() + ": cannot resolve '" + a.host + "': " + gai_strerror(gai));
  std::string why = "no address";
  for (addrinfo* ai = found; ai; ai = ai->ai_next) {
    const int fd = ::socket(ai->ai_family, ai->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, ai->ai_protocol);
    if (fd < 0) continue;
    if (::connect(fd, ai->ai_addr, ai->ai_addrlen) != 0 && errno != EINPROGRESS) {
      why = std::strerror(errno);
      ::close(fd);
      continue;
    }
    pollfd p{fd, POLLOUT, 0};
    const int n = ::poll(&p, 1, int(timeout_s * 1000));
    int err = 0;
    socklen_t len = sizeof err;
    if (n == 1 && ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) == 0 && err == 0) {
      freeaddrinfo(found);
      const int one = 1;  // commands are short: do not let Nagle hold them back
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      ::setsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &one, sizeof one);
      return fd;
    }
    why = n == 0 ? "no answer within " + seconds(timeout_s) : std::strerror(err ? err : errno);
    ::close(fd);
  }
  freeaddrinfo(found);
  throw RuntimeFailure(a.describe() + ": cannot connect: " + why);
}

std::string printable(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c >= 32 && c < 127) {
      out.push_back(char(c));
    } else {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", c);
      out += b;
    }
  }
  return out;
}

}  // namespace

Port::Port(PortAddress address, double reply_timeout_s, const std::string& driver)
    : address_(std::move(address)), name_(driver + " " + address_.describe()), reply_timeout_s_(reply_timeout_s) {}

Port::~Port() {
  std::lock_guard<std::mutex> lock(mu_);
  close_locked();
}

long Port::connections() const {
  std::lock_guard<std::mutex> lock(mu_);
  return connections_;
}

Port::Session Port::session() {
  std::unique_lock<std::mutex> lock(mu_);
  if (fd_ < 0) open_locked();
  return Session(*this, std::move(lock));
}

void Port::open_locked() {
  const auto now = Clock::now();
  if (connections_ > 0 && now < next_attempt_) {
    const double wait_s = std::chrono::duration<double>(next_attempt_ - now).count();
    throw RuntimeFailure(name_ + ": not connected (" + last_error_ + "); next attempt in " + seconds(wait_s));
  }
  try {
    if (address_.kind == PortAddress::Kind::tcp) {
      fd_ = connect_tcp(address_, reply_timeout_s_);
    } else {
      serial_ = SerialHandle::open(address_.device, address_.baud);
      fd_ = serial_->fd();
    }
  } catch (const RuntimeFailure& e) {
    // Never connected: every attempt is made (a first open fails at once,
    // as it should). After a connection was lost: back off.
    backoff_s_ = backoff_s_ == 0 ? kFirstBackoffS : std::min(kMaxBackoffS, backoff_s_ * 2);
    next_attempt_ =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(backoff_s_));
    last_error_ = e.what();
    throw;
  }
  ++connections_;
  backoff_s_ = 0;
  buffer_.clear();
}

void Port::close_locked() {
  if (serial_) {
    serial_.reset();  // closes the descriptor
  } else if (fd_ >= 0) {
    ::close(fd_);
  }
  fd_ = -1;
  buffer_.clear();
}

void Port::lost(const std::string& why) {
  close_locked();
  last_error_ = "connection lost: " + why;
  backoff_s_ = 0;
  next_attempt_ = Clock::now();  // the first reconnect is tried at once
  throw RuntimeFailure(name_ + ": connection lost: " + why);
}

void Port::write_all(std::string_view bytes) {
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(reply_timeout_s_));
  while (!bytes.empty()) {
    const ssize_t n = address_.kind == PortAddress::Kind::tcp ? ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL)
                                                              : ::write(fd_, bytes.data(), bytes.size());
    if (n > 0) {
      bytes.remove_prefix(size_t(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) lost(std::string("write failed: ") + std::strerror(errno));
    const int left_ms = int(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count());
    if (left_ms <= 0) throw RuntimeFailure(name_ + ": cannot write within " + seconds(reply_timeout_s_));
    pollfd p{fd_, POLLOUT, 0};
    ::poll(&p, 1, left_ms);
    if (p.revents & (POLLERR | POLLHUP)) lost("hang-up while writing");
  }
}

bool Port::read_some(Clock::time_point deadline) {
  while (true) {
    const int left_ms = int(std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count());
    if (left_ms <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    const int n = ::poll(&p, 1, left_ms);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    char chunk[1024];
    const ssize_t got = ::read(fd_, chunk, sizeof chunk);
    if (got > 0) {
      buffer_.append(chunk, size_t(got));
      return true;
    }
    if (got == 0) lost("closed by the other end");
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) {
      if (p.revents & (POLLHUP | POLLERR)) lost("hang-up");
      continue;
    }
    lost(std::string("read failed: ") + std::strerror(errno));
  }
}

void Port::Session::send(std::string_view bytes) { port_.write_all(bytes); }

std::string Port::Session::read_line(const std::string& command) { return read_line(command, port_.reply_timeout_s_); }

std::string Port::Session::read_line(const std::string& command, double timeout_s) {
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  while (true) {
    const auto nl = port_.buffer_.find('\n');
    if (nl != std::string::npos) {
      std::string line = port_.buffer_.substr(0, nl);
      port_.buffer_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return line;
    }
    if (port_.buffer_.size() > 64 * 1024) {
      port_.buffer_.clear();
      throw RuntimeFailure(port_.name_ + ": garbled reply to '" + printable(command) + "': 64 KiB without a line end");
    }
    if (!port_.read_some(deadline)) {
      const std::string partial =
          port_.buffer_.empty() ? "" : " (got '" + printable(port_.buffer_.substr(0, 80)) + "')";
      throw RuntimeFailure(port_.name_ + ": no reply to '" + printable(command) + "' within " + seconds(timeout_s) +
                           partial);
    }
  }
}

void Port::Session::resync() {
  // Quiet for 100 ms (or 1 s of continuous noise at most) and the line is clean.
  const auto until = Clock::now() + std::chrono::seconds(1);
  port_.buffer_.clear();
  if (port_.fd_ < 0) return;
  while (Clock::now() < until) {
    const auto quiet = std::min(until, Clock::now() + std::chrono::milliseconds(100));
    try {
      if (!port_.read_some(quiet)) break;
    } catch (const RuntimeFailure&) {
      return;  // the connection went; the next session reconnects
    }
    port_.buffer_.clear();
  }
  port_.buffer_.clear();
}

}  // namespace multiscope::stage
