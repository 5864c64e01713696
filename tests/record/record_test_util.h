#pragma once
// Frames and planes the recording tests write and then expect back, and a
// child process for the tests that fill a disk or die before closing.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <string>

#include "multiscope/record/ome_xml.h"

namespace multiscope::testing {

// Frame i of a test recording: noise of its own seed, so any page can be checked.
inline cv::Mat test_frame(int i, cv::Size size = {64, 48}) {
  cv::Mat m(size, CV_8UC1);
  cv::RNG rng(uint64_t(1000 + i));
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

// Plane i: times and positions that are not round in decimal, so that any
// rounding on the way would show.
inline record::OmePlane test_plane(int i) {
  record::OmePlane p;
  p.delta_t_s = i / 30.0 + 1e-7 * i;
  p.position_um = cv::Point3d(-1234.5 + i / 3.0, 987.25 - i * 0.1, 10.0 / 7.0 + i);
  if (i % 2 == 0) p.exposure_s = 0.01 / 3.0;
  return p;
}

inline bool same_plane(const record::OmePlane& a, const record::OmePlane& b) {
  return a.delta_t_s == b.delta_t_s && a.position_um == b.position_um && a.exposure_s == b.exposure_s;
}

inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto d =
      std::filesystem::temp_directory_path() / ("multiscope_record_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Runs `body` in a child process; its exit code (or -1 when killed).
inline int in_child(const std::function<int()>& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    int code = 99;
    try {
      code = body();
    } catch (...) {
      code = 98;
    }
    std::fflush(nullptr);
    ::_exit(code);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace multiscope::testing
