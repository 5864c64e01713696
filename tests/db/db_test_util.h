#pragma once
// What the parts-database tests share: a scratch directory per test, the
// simulator's IC, its region in world um, and where a model's match puts the
// part's centre.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "multiscope/match/ncc_model.h"
#include "multiscope/match/ncc_search.h"
#include "multiscope/sim/microscope.h"

namespace multiscope::db::testing {

namespace fs = std::filesystem;

class ScratchDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("multiscope_db_" + std::string(info->test_suite_name()) + "_" + info->name() +
                                        "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

inline std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}

// The IC's outline (body and leads) in world um at stage `stage_um`, as a
// cv::RotatedRect (clockwise angle; the scene's angles are counter-clockwise).
inline cv::RotatedRect ic_region_um(const sim::PlacedPart& p, cv::Point2d stage_um = {0, 0}) {
  return cv::RotatedRect(cv::Point2f(float(p.x_um + stage_um.x), float(p.y_um + stage_um.y)),
                         cv::Size2f(float(p.spec.length_um), float(p.spec.width_um + 2 * p.spec.lead_length_um)),
                         float(-p.angle_deg));
}

// The part's centre from a match of a model whose centre is offset_px from
// the part's centre (as the tracker computes it), and the match's turn.
inline cv::Point2d part_center(const match::Match& m, cv::Point2d offset_px) {
  const double a = m.angle_deg * CV_PI / 180, c = std::cos(a), s = std::sin(a);
  return {m.x + c * offset_px.x + s * offset_px.y, m.y - s * offset_px.x + c * offset_px.y};
}

// The best match of the model anywhere in the frame, at any angle.
inline std::optional<match::Match> best_match(const match::NccModel& model, const cv::Mat& frame) {
  match::SearchOptions so;
  so.angles = model.options().angles;
  so.min_score = 50;
  const auto found = match::find_matches(model, frame, so);
  if (found.empty()) return std::nullopt;
  return found[0];
}

}  // namespace multiscope::db::testing
