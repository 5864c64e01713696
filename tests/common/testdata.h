#pragma once
// Real test images unpacked from Debian packages by scripts/fetch-test-data.sh
// (`make testdata`) under <build>/testdata/root, or MULTISCOPE_TESTDATA/root.
// Nothing of them is committed; tests skip, saying so, when an image is absent.
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>

#include "multiscope/image/grey.h"

namespace multiscope::testing {

inline std::filesystem::path testdata_root() {
  const char* env = std::getenv("MULTISCOPE_TESTDATA");
  return std::filesystem::path(env && *env ? env : MULTISCOPE_TESTDATA_DEFAULT) / "root";
}

// The image as 8-bit grey, or empty when it is not there.
inline cv::Mat read_testdata_or_empty(const char* dir, const char* name) {
  const std::filesystem::path p = testdata_root() / dir / name;
  std::error_code ec;
  if (!std::filesystem::exists(p, ec)) return {};
  return image::read_grey8(p.string());
}

}  // namespace multiscope::testing

#define LOAD_OR_SKIP(var, dir, name)                                             \
  const cv::Mat var = ::multiscope::testing::read_testdata_or_empty(dir, name);  \
  if (var.empty())                                                               \
  GTEST_SKIP() << (::multiscope::testing::testdata_root() / dir / name).string() \
               << " is absent: run `make testdata` (scripts/fetch-test-data.sh) or set MULTISCOPE_TESTDATA"
