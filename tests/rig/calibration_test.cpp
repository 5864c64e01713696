#include "multiscope/rig/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::rig {
namespace {

// A textured stage plate at 4 um per texture pixel, smooth at the low zoom's
// sampling (no aliasing), and views rendered from it through known affines:
// the calibration must recover those affines.
struct PlateRig {
  static constexpr double kPlateUmPerPx = 4.0;
  cv::Mat plate;
  cv::Point2d plate_origin_px;
  std::vector<geometry::ViewGeometry> truth;
  double noise_sigma = 0;

  PlateRig() {
    plate = image::random_texture({3000, 2400}, 11, 6.0, 40, 215);
    plate_origin_px = {1500, 1200};
    truth = {geometry::ViewGeometry::from_parameters("low", 1.0, {640, 480}, 14.39 * 1.0012, 0.41, {322.7, 237.15}),
             geometry::ViewGeometry::from_parameters("mid", 1.5, {640, 480}, 14.39 / 1.497, -0.63, {317.2, 242.6}),
             geometry::ViewGeometry::from_parameters("high", 3.0, {640, 480}, 14.39 / 2.996, 0.0, {319.5, 239.5})};
  }

  cv::Mat render(size_t v, cv::Point2d stage_um, uint64_t seed) const {
    const cv::Matx23d& a = truth[v].px_from_um;
    const cv::Matx22d inv = cv::Matx22d(a(0, 0), a(0, 1), a(1, 0), a(1, 1)).inv();
    const double k = 1.0 / kPlateUmPerPx;
    // view px p -> world inv (p - t) -> plate (world - s) -> texture px.
    const cv::Vec2d off = -(inv * cv::Vec2d(a(0, 2), a(1, 2)));
    cv::Matx23d m(k * inv(0, 0), k * inv(0, 1), k * (off[0] - stage_um.x) + plate_origin_px.x, k * inv(1, 0),
                  k * inv(1, 1), k * (off[1] - stage_um.y) + plate_origin_px.y);
    cv::Mat out;
    cv::warpAffine(plate, out, m, truth[v].size_px, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT);
    if (noise_sigma > 0) {
      cv::Mat n(out.size(), CV_32F), f;
      cv::RNG(seed).fill(n, cv::RNG::NORMAL, 0, noise_sigma);
      out.convertTo(f, CV_32F);
      f += n;
      f.convertTo(out, CV_8U);
    }
    return out;
  }
};

RigConfig nominal_rig() { return rig_preset("realistic"); }

void expect_recovers_truth(const PlateRig& pr) {
  const RigConfig rig = nominal_rig();
  uint64_t frame = 0;
  const CaptureFn capture = [&](cv::Point2d s) {
    ++frame;
    std::vector<cv::Mat> v;
    for (size_t i = 0; i < pr.truth.size(); ++i) v.push_back(pr.render(i, s, frame * 10 + i));
    return v;
  };
  const auto result = calibrate_views(rig, capture, default_plan(rig));
  ASSERT_EQ(result.size(), 3u);
  for (size_t v = 0; v < 3; ++v) {
    const geometry::ViewGeometry& g = result[v].geometry;
    const geometry::ViewGeometry& t = pr.truth[v];
    const double scale_err_pct = (g.um_per_px() / t.um_per_px() - 1) * 100;
    const double rot_err = g.rotation_deg() - t.rotation_deg();
    const double ctr_err = cv::norm(g.center_px() - t.center_px());
    std::cout << "[ figures  ] " << t.name << ": scale error " << scale_err_pct << " %, rotation error " << rot_err
              << " deg, centre error " << ctr_err << " px, residual " << result[v].fit.rms_px << " px, "
              << result[v].fit.inliers << "/" << result[v].fit.samples << " positions\n";
    EXPECT_LE(std::abs(scale_err_pct), 0.02) << t.name;
    EXPECT_LE(std::abs(rot_err), 0.01) << t.name;
    EXPECT_LE(ctr_err, 0.2) << t.name;
    EXPECT_GE(result[v].fit.inliers, 20);
  }
}

TEST(Calibration, RecoversKnownAffinesNoiseless) { expect_recovers_truth(PlateRig()); }

TEST(Calibration, RecoversKnownAffinesWithSensorNoise) {
  PlateRig pr;
  pr.noise_sigma = 3.0;
  expect_recovers_truth(pr);
}

TEST(Calibration, FitRejectsOutliersAndReportsResiduals) {
  // px = M s + c exactly, plus one gross outlier.
  const cv::Matx23d m(0.0695, 0.0004, 321.0, -0.0004, 0.0695, 238.5);
  std::vector<StagePoint> pts;
  for (int j = -2; j <= 2; ++j)
    for (int i = -2; i <= 2; ++i) {
      const cv::Point2d s(400.0 * i, 300.0 * j);
      pts.push_back({s, {m(0, 0) * s.x + m(0, 1) * s.y + m(0, 2), m(1, 0) * s.x + m(1, 1) * s.y + m(1, 2)}});
    }
  pts[7].px.x += 5.0;
  const AffineFit f = fit_stage_affine(pts);
  EXPECT_EQ(f.inliers, 24);
  EXPECT_LT(f.rms_px, 1e-6);
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.px_from_stage(i, k), m(i, k), 1e-9);
}

TEST(Calibration, DegenerateOrTooFewPointsAreErrors) {
  EXPECT_THROW(fit_stage_affine({{{0, 0}, {1, 1}}, {{1, 0}, {2, 1}}}), InputError);
  std::vector<StagePoint> line;
  for (int i = 0; i < 9; ++i) line.push_back({{100.0 * i, 0}, {7.0 * i, 3}});
  EXPECT_THROW(fit_stage_affine(line), InputError);
}

TEST(Calibration, FlatViewIsAnError) {
  const RigConfig rig = nominal_rig();
  const CaptureFn flat = [](cv::Point2d) {
    return std::vector<cv::Mat>(3, cv::Mat(480, 640, CV_8UC1, cv::Scalar(90)));
  };
  try {
    calibrate_views(rig, flat, default_plan(rig));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no texture"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace multiscope::rig
