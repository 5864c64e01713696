// The error classes as a user meets them (docs/errors.md): one stderr line,
// and exit 2 for bad input, 1 for a runtime failure, 3 for a bug.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>

#include "common/cli_fixture.h"
#include "common/loopback.h"
#include "exit_status.h"
#include "multiscope/common/error.h"

namespace multiscope::cli {
namespace {

int code_of(std::exception_ptr e, std::string* line = nullptr) {
  std::ostringstream err;
  const int code = report_error(e, err);
  if (line) *line = err.str();
  return code;
}

TEST(ExitStatus, EachClassHasItsCodeAndOneLine) {
  std::string line;
  EXPECT_EQ(code_of(std::make_exception_ptr(InputError("--rig x: no such file")), &line), 2);
  EXPECT_EQ(line, "multiscope: --rig x: no such file\n");
  EXPECT_EQ(code_of(std::make_exception_ptr(CLI::ExtrasError({"--what"}))), 2);
  EXPECT_EQ(code_of(std::make_exception_ptr(RuntimeFailure("tcp://127.0.0.1:5561: no reply")), &line), 1);
  EXPECT_EQ(line, "multiscope: tcp://127.0.0.1:5561: no reply\n");
  EXPECT_EQ(code_of(std::make_exception_ptr(std::logic_error("a bug")), &line), 3);
  EXPECT_EQ(line, "multiscope: internal error: a bug\n");
  // An OpenCV error that reaches main() was not about user input: the library converts those.
  EXPECT_EQ(code_of(std::make_exception_ptr(cv::Exception(-215, "assertion", "f", "file.cpp", 1)), &line), 3);
  EXPECT_NE(line.find("internal error"), std::string::npos);
  EXPECT_EQ(code_of(std::make_exception_ptr(42)), 3);
}

class ErrorsCli : public testing::CliTest {};

// A port this process listens on, so that nobody else can bind it.
class HeldPort {
 public:
  HeldPort() { fd_ = testing::listen_loopback(1, port_); }
  ~HeldPort() { ::close(fd_); }
  int port() const { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
};

TEST_F(ErrorsCli, BadInputIsExit2) {
  const auto r = run({"match", (dir_ / "none.png").string(), (dir_ / "none2.png").string()});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(testing::count_lines(r.err), 1) << r.err;
}

TEST_F(ErrorsCli, AnAddressInUseIsARuntimeFailure) {
  const HeldPort held;
  const auto r = run({"web", "--bind", "127.0.0.1:" + std::to_string(held.port()), "--no-stage", "--no-vision"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(testing::count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("cannot bind"), std::string::npos) << r.err;
}

TEST_F(ErrorsCli, ANodeThatDoesNotAnswerIsARuntimeFailure) {
  // Keys where the rig's clients look for them, and a vision "node" that never answers.
  const std::string state = (dir_ / "stage").string();
  for (const char* name : {"stage", "client"})
    ASSERT_EQ(run({"keys", "--out", state + "/keys", "--name", name}).code, 0);
  const HeldPort silent;  // accepts connections and never speaks ZeroMQ's protocol
  const auto r = run({"task", "center", "--part", "IC", "--stage-state", state, "--vision",
                      "tcp://127.0.0.1:" + std::to_string(silent.port()), "--timeout-s", "5"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(testing::count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("no reply"), std::string::npos) << r.err;
}

// Every command's --out folder is made the same way: a file in the way is the
// user's mistake, a folder the file system will not make is a runtime failure.
TEST_F(ErrorsCli, AnOutputFolderInTheWayOrImpossibleGetsItsOwnExitCode) {
  const std::string file = (dir_ / "a_file").string();
  std::ofstream(file) << "x";
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"example", "--out", file}, {"simulate", "--frames", "1", "--out", file + "/sub"}}) {
    const auto r = run(args);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(testing::count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("--out " + args.back()), std::string::npos) << r.err;
  }
  // procfs refuses new folders, even to root.
  const auto r = run({"example", "--out", "/proc/self/multiscope-out"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot create the directory"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace multiscope::cli
