#pragma once
// Runs the stage emulator (MULTISCOPE_STAGE_EMULATOR) as a child process:
// its pty behind a link in a scratch folder, its TCP port, and its control
// channel on stdin/stdout (one line out, one JSON line back).
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace multiscope::testing {

class EmulatorProcess {
 public:
  // `protocol` is pi-gcs or zaber; `args` are more emulator flags.
  EmulatorProcess(const std::string& protocol, const std::filesystem::path& dir, std::vector<std::string> args = {})
      : link_((dir / (protocol + "-tty")).string()) {
    std::filesystem::create_directories(dir);
    int in[2], out[2];
    if (pipe(in) != 0 || pipe(out) != 0) throw std::runtime_error("pipe");
    std::vector<std::string> argv_s = {MULTISCOPE_STAGE_EMULATOR, "--protocol", protocol, "--link", link_};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    const std::string err = (dir / (protocol + "-emulator-stderr.txt")).string();
    pid_ = fork();
    if (pid_ == 0) {
      dup2(in[0], STDIN_FILENO);
      dup2(out[1], STDOUT_FILENO);
      const int e = open(err.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (e >= 0) dup2(e, STDERR_FILENO);
      close(in[1]);
      close(out[0]);
      std::vector<char*> argv;
      for (auto& a : argv_s) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(in[0]);
    close(out[1]);
    to_ = in[1];
    from_ = out[0];
    const auto start = read_json(std::chrono::seconds(30));
    if (!start) throw std::runtime_error("the stage emulator printed no start-up line");
    pty_ = start->at("pty").get<std::string>();
    tcp_port_ = start->at("tcp_port").get<int>();
  }
  ~EmulatorProcess() {
    if (to_ >= 0) close(to_);  // the emulator exits when its stdin ends
    if (pid_ > 0) {
      for (int i = 0; i < 200; ++i) {
        if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
          pid_ = -1;
          break;
        }
        usleep(10000);
      }
      if (pid_ > 0) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
      }
    }
    if (from_ >= 0) close(from_);
  }
  EmulatorProcess(const EmulatorProcess&) = delete;
  EmulatorProcess& operator=(const EmulatorProcess&) = delete;

  const std::string& link() const { return link_; }
  const std::string& pty() const { return pty_; }
  int tcp_port() const { return tcp_port_; }

  // A control line ("garbage 1", "status"); its JSON answer.
  nlohmann::json control(const std::string& line) {
    const std::string l = line + "\n";
    if (write(to_, l.data(), l.size()) != ssize_t(l.size())) throw std::runtime_error("emulator control: write");
    const auto j = read_json(std::chrono::seconds(30));
    if (!j) throw std::runtime_error("emulator control: no answer to '" + line + "'");
    return *j;
  }
  nlohmann::json status() { return control("status"); }

 private:
  std::optional<nlohmann::json> read_json(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        const std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return nlohmann::json::parse(line);
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{from_, POLLIN, 0};
      if (poll(&p, 1, int(left.count())) <= 0) continue;
      char chunk[4096];
      const ssize_t n = read(from_, chunk, sizeof chunk);
      if (n <= 0) return std::nullopt;
      buffer_.append(chunk, size_t(n));
    }
  }

  std::string link_, pty_, buffer_;
  int tcp_port_ = 0;
  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
};

}  // namespace multiscope::testing
