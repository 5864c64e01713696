#pragma once
// A controller's port: a serial line or a TCP connection, as a stream of
// lines. One lock per port: every exchange (a command and its reply) runs in
// a Session that holds it, so two threads never interleave on the wire.
//
// A dropped connection (EOF, hang-up, an I/O error) closes the port; the next
// session reconnects, no sooner than a back-off that doubles from 50 ms to
// 2 s while attempts fail, so a poller retrying every few milliseconds does
// not hammer a device that is gone. Every failure is a RuntimeFailure naming
// the port and what happened.
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "multiscope/stage/stage_uri.h"

namespace multiscope::stage {

class SerialHandle;

class Port {
 public:
  // `driver` prefixes every message ("pi-gcs serial:///dev/ttyUSB0: ...").
  Port(PortAddress address, double reply_timeout_s, const std::string& driver);
  ~Port();
  Port(const Port&) = delete;
  Port& operator=(const Port&) = delete;

  class Session {
   public:
    // Writes all of `bytes` (within the reply timeout).
    void send(std::string_view bytes);
    // The next line without its CR/LF. `command` names what it answers in
    // the error: "no reply to 'POS?' within 2 s from tcp://...".
    std::string read_line(const std::string& command);
    std::string read_line(const std::string& command, double timeout_s);
    // After a garbled or a missing reply: discards what arrives until the
    // line has been quiet for a moment, so the next reply is the next
    // command's (a late reply to the old one is not taken for it).
    void resync();
    Port& port() { return port_; }

   private:
    friend class Port;
    Session(Port& p, std::unique_lock<std::mutex> lock) : port_(p), lock_(std::move(lock)) {}
    Port& port_;
    std::unique_lock<std::mutex> lock_;
  };

  // Locks the port (waits for another thread's exchange) and connects it
  // when it is not.
  Session session();
  const std::string& name() const { return name_; }
  double reply_timeout_s() const { return reply_timeout_s_; }
  // How many times the port has been opened (a reconnect makes it 2, ...).
  long connections() const;

 private:
  using Clock = std::chrono::steady_clock;
  void open_locked();
  void close_locked();
  [[noreturn]] void lost(const std::string& why);
  void write_all(std::string_view bytes);
  bool read_some(Clock::time_point deadline);  // false on timeout

  PortAddress address_;
  std::string name_;
  double reply_timeout_s_;
  mutable std::mutex mu_;
  int fd_ = -1;
  std::unique_ptr<SerialHandle> serial_;
  std::string buffer_;  // read, not yet returned
  long connections_ = 0;
  std::string last_error_;
  Clock::time_point next_attempt_{};
  double backoff_s_ = 0;
};

}  // namespace multiscope::stage
