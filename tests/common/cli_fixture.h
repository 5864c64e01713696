#pragma once
// A test fixture for CLI tests: a scratch directory per test (removed after
// it), running the binary in it, and the check that bad input is one stderr
// line naming the input, with exit code 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include "common/cli_runner.h"

namespace multiscope::testing {

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("multiscope_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_suite()->name()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  virtual CliResult run(const std::vector<std::string>& a) const { return run_cli(a, dir_); }
  void expect_input_error(const std::vector<std::string>& a, const std::string& names) const {
    const CliResult r = run(a);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << "stderr should name '" << names << "': " << r.err;
  }
  std::filesystem::path dir_;
};

}  // namespace multiscope::testing
