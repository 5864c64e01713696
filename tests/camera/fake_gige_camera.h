#pragma once
// Aravis's fake GigE Vision camera (arv-fake-gv-camera-0.8, Debian's
// aravis-tools) run as a real process on loopback, as device
// Aravis-Fake-GV01 at 127.0.0.1. The test starts it, kills it (a camera
// unplugged) and starts it again. Ready means it answers a GVCP discovery
// on UDP port 3956 (GigE Vision 2.0, section 15: the 8-byte command header
// 0x42, flags, DISCOVERY_CMD 0x0002, length 0, request id).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace multiscope::testing {

inline constexpr const char* kFakeGigeId = "Aravis-Fake-GV01";

// True when something answers a GigE Vision discovery at 127.0.0.1:3956.
inline bool gige_discovery_answers(int timeout_ms = 200) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(3956);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const unsigned char discovery[8] = {0x42, 0x11, 0x00, 0x02, 0x00, 0x00, 0x00, 0x01};
  bool answered = false;
  if (::sendto(fd, discovery, sizeof discovery, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) ==
      ssize_t(sizeof discovery)) {
    pollfd p{fd, POLLIN, 0};
    unsigned char ack[600];
    // A discovery ack: status 0, answer DISCOVERY_ACK 0x0003.
    if (::poll(&p, 1, timeout_ms) == 1 && ::recv(fd, ack, sizeof ack, 0) >= 8) answered = ack[3] == 0x03;
  }
  ::close(fd);
  return answered;
}

class FakeGigeCamera {
 public:
  // `extra` goes on the fake's command line (e.g. {"-r", "200"}: lose 20% of the stream's packets).
  explicit FakeGigeCamera(std::vector<std::string> extra = {}) : extra_(std::move(extra)) {}
  ~FakeGigeCamera() { kill(); }
  FakeGigeCamera(const FakeGigeCamera&) = delete;
  FakeGigeCamera& operator=(const FakeGigeCamera&) = delete;

  // Throws when another camera holds the port, or the fake does not come up.
  void start() {
    if (pid_ > 0) return;
    if (gige_discovery_answers())
      throw std::runtime_error("a GigE Vision camera already answers at 127.0.0.1:3956 (another fake running?)");
    std::vector<std::string> args = {"arv-fake-gv-camera-0.8", "-i", "127.0.0.1"};
    args.insert(args.end(), extra_.begin(), extra_.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execvp(argv[0], argv.data());
      ::_exit(127);
    }
    if (pid_ < 0) throw std::runtime_error("fork failed");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (!gige_discovery_answers()) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error(WIFEXITED(status) && WEXITSTATUS(status) == 127
                                     ? "arv-fake-gv-camera-0.8 is not installed (aravis-tools)"
                                     : "arv-fake-gv-camera-0.8 exited at start");
      }
      if (std::chrono::steady_clock::now() > deadline) throw std::runtime_error("the fake camera never answered");
    }
  }

  // As a camera that loses power: no goodbye.
  void kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

  bool running() const { return pid_ > 0; }

 private:
  std::vector<std::string> extra_;
  pid_t pid_ = -1;
};

}  // namespace multiscope::testing
