// The paper's experiments against the targets, at full size: these
// are the numbers `multiscope experiment` prints.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "experiments/recognition.h"
#include "experiments/servo_runs.h"
#include "experiments/table2.h"
#include "experiments/table3.h"
#include "multiscope/common/error.h"

namespace multiscope::experiments {
namespace {

ExperimentRig rig_named(const std::string& name) {
  RigSetup s;
  s.rig = name;
  return make_rig(s);
}

TEST(ExperimentRig, CalibratesTheRealisticRigButNotThePaperOne) {
  const ExperimentRig paper = rig_named("paper");
  EXPECT_FALSE(paper.calibrated);
  EXPECT_NEAR(paper.expected_ratio(1), 1.5, 1e-9);
  EXPECT_NEAR(paper.expected_ratio(2), 3.0, 1e-9);
  const ExperimentRig real = rig_named("realistic");
  EXPECT_TRUE(real.calibrated);
  // The realistic optics have the paper's measured ratios, not the nominal
  // ones; calibration must find them, not the nominal 1.5 and 3.0.
  for (size_t v = 1; v < 3; ++v) EXPECT_NEAR(real.expected_ratio(v) / real.true_ratio(v), 1.0, 1e-4) << v;
  EXPECT_GT(std::abs(real.true_ratio(1) / 1.5 - 1), 1e-3);
}

void check_table2(const std::string& name, double max_error_pct) {
  const Table2Result r = run_table2(rig_named(name));
  ASSERT_EQ(r.views.size(), 3u);
  for (const auto& v : r.views) {
    std::cout << "[ figures  ] table2 " << name << " " << v.name << ": " << v.distance_px << " px (true "
              << v.true_distance_px << "), ratio " << v.ratio << " expected " << v.expected_ratio << ", error "
              << v.ratio_error_pct << " %\n";
    EXPECT_EQ(v.frames, 10) << v.name;
    EXPECT_LE(std::abs(v.ratio_error_pct), max_error_pct) << v.name;
    EXPECT_NEAR(v.distance_px, v.true_distance_px, 0.5) << v.name;
  }
  EXPECT_NEAR(r.measured_distance_um, r.true_distance_um, 2.0);
}

TEST(Table2, DistanceRatiosOnThePaperRig) { check_table2("paper", 0.02); }
TEST(Table2, DistanceRatiosOnTheRealisticRigAfterCalibration) { check_table2("realistic", 0.05); }

void check_table3(const std::string& name) {
  const Table3Result r = run_table3(rig_named(name));
  EXPECT_EQ(r.frames, 1200);
  for (const auto& v : r.views) {
    std::cout << "[ figures  ] table3 " << name << " " << v.name << ": " << v.moving_distance_px << " px (true "
              << v.true_moving_distance_px << "), ratio " << v.ratio << ", error " << v.ratio_error_pct
              << " %, fit rms " << v.fit_rms_px << " px, lost " << v.lost_frames << "\n";
    EXPECT_EQ(v.lost_frames, 0) << v.name;
    EXPECT_LE(std::abs(v.ratio_error_pct), 0.1) << v.name;
    EXPECT_NEAR(v.moving_distance_px, v.true_moving_distance_px, 0.002 * v.true_moving_distance_px) << v.name;
  }
  // The plot's samples: one per frame, the stage following the sine.
  ASSERT_EQ(r.samples.size(), 1200u);
  double lo = 1e9, hi = -1e9;
  for (const auto& s : r.samples) lo = std::min(lo, s.stage_um), hi = std::max(hi, s.stage_um);
  EXPECT_NEAR(hi - lo, 1000, 5);
}

TEST(Table3, SineTrackingOnThePaperRig) { check_table3("paper"); }
TEST(Table3, SineTrackingOnTheRealisticRig) { check_table3("realistic"); }

TEST(Recognition, AtLeast99PercentInEveryViewOnTheRealisticRig) {
  const RecognitionResult r = run_recognition(rig_named("realistic"));
  EXPECT_EQ(r.angles, 380);
  for (const auto& v : r.views) {
    std::cout << "[ figures  ] recognition " << v.name << ": " << v.rate_pct << " % of " << v.trials << ", worst at "
              << v.worst_angle_deg << " deg, max error " << v.max_position_error_px << " px / " << v.max_angle_error_deg
              << " deg, min score " << v.min_score << "\n";
    EXPECT_EQ(v.trials, 380) << v.name;
    EXPECT_GE(v.rate_pct, 99.0) << v.name;
  }
}

TEST(Recognition, AMissIsAMiss) {
  // Tolerances too tight for any match: nothing may count as recognised.
  RecognitionOptions o;
  o.random_angles = 3;
  o.sweep_step_deg = 120;
  o.position_tol_px = 1e-6;
  const RecognitionResult r = run_recognition(rig_named("paper"), o);
  for (const auto& v : r.views) EXPECT_EQ(v.recognised, 0) << v.name;
}

TEST(Servo, TwentyRandomStartsAllCentredOnTheRealisticRig) {
  const ServoRunsResult r = run_servo(rig_named("realistic"));
  std::cout << "[ figures  ] servo: " << r.succeeded << "/" << r.runs << " centred, median " << r.median_time_s
            << " s, max residual " << r.max_residual_px << " px / " << r.max_residual_um << " um, truth "
            << r.max_true_residual_px << " px\n";
  EXPECT_EQ(r.runs, 20);
  EXPECT_EQ(r.succeeded, 20);
  EXPECT_LE(r.max_residual_px, 0.5);
  // The vision's own residual is honest: the truth agrees within the tolerance.
  EXPECT_LE(r.max_true_residual_px, 0.5);
  // Starts spread over the field: at least one far off centre.
  double far = 0;
  for (const auto& x : r.list) far = std::max(far, cv::norm(x.start_um));
  EXPECT_GT(far, 1500);
}

TEST(ExperimentInput, PartsOutsideTheHighZoomAreRefused) {
  Table2Options o;
  o.part_a = {-2500, 0, 0};
  try {
    run_table2(rig_named("paper"), o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not wholly inside view"), std::string::npos) << e.what();
  }
}

TEST(ExperimentInput, BadOptionsAreRefused) {
  const ExperimentRig rig = rig_named("paper");
  Table3Options t3;
  t3.cycles = 0;
  EXPECT_THROW(run_table3(rig, t3), InputError);
  ServoRunsOptions sv;
  sv.runs = 0;
  EXPECT_THROW(run_servo(rig, sv), InputError);
  RecognitionOptions rc;
  rc.random_angles = 0;
  rc.sweep_step_deg = 0;
  EXPECT_THROW(run_recognition(rig, rc), InputError);
  EXPECT_THROW(calibrate_from_string("maybe"), InputError);
}

}  // namespace
}  // namespace multiscope::experiments
