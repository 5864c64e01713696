// Geometry of the rendered frames: scale per view, sub-pixel moves, agreement
// with the ground truth, the plate moving with the stage.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "multiscope/sim/microscope.h"
#include "sim_helpers.h"

namespace multiscope::sim {
namespace {

using testing::centroid;
using testing::flat_scene;
using testing::part_at;

constexpr double kPlateGrey = 150;

TEST(SimRender, StageMoveOf1000UmIsThePapersPixelsInEveryView) {
  // Table 3: 69.5 / 104.4 / 208.6 px measured; 14.39 um/px gives 69.49 / 104.24 / 208.48.
  const MicroscopeSimulator sim(paper_optics(), flat_scene(part_at(-500, 100, 0)));
  const double nominal[] = {69.5, 104.25, 208.5};
  for (int c = 0; c < 3; ++c) {
    const cv::Point2d a = centroid(sim.render_ideal(c, {0, 0}), kPlateGrey);
    const cv::Point2d b = centroid(sim.render_ideal(c, {1000, 0}), kPlateGrey);
    const double expected = 1000.0 / sim.optics().cameras[size_t(c)].truth.um_per_px();
    std::printf("[ scale    ] view %d: 1000 um = %.4f px (geometry %.4f, nominal %.2f)\n", c, b.x - a.x, expected,
                nominal[c]);
    EXPECT_NEAR(b.x - a.x, nominal[c], 0.05);
    EXPECT_NEAR(b.x - a.x, expected, 0.01);
    EXPECT_NEAR(b.y - a.y, 0.0, 0.01);
  }
}

TEST(SimRender, TenthOfAPixelMovesTheCentroidByATenth) {
  // In the low view a 0.1 px move is 1.439 um; at zoom 1.5 and 3 it is 0.15 and 0.3 px.
  // Axis-aligned edges are the hard case for supersampling; area coverage has no steps.
  const double step_um = 0.1 * 14.39;
  for (double angle : {0.0, 17.0}) {
    double worst = 0;
    std::vector<cv::Point2d> prev(3);
    for (int i = 0; i <= 10; ++i) {
      const MicroscopeSimulator sim(paper_optics(), flat_scene(part_at(120 + i * step_um, -40, angle)));
      for (int c = 0; c < 3; ++c) {
        const cv::Point2d now = centroid(sim.render_ideal(c, {0, 0}), kPlateGrey);
        if (i > 0) {
          const double expected = 0.1 * sim.optics().cameras[size_t(c)].truth.zoom;
          EXPECT_NEAR(now.x - prev[size_t(c)].x, expected, 0.01) << "view " << c << " step " << i;
          EXPECT_NEAR(now.y - prev[size_t(c)].y, 0.0, 0.01);
          worst = std::max(worst, std::abs(now.x - prev[size_t(c)].x - expected));
        }
        prev[size_t(c)] = now;
      }
    }
    std::printf("[ subpixel ] angle %.0f: worst error of a 0.1 px step %.5f px\n", angle, worst);
  }
  // Quantised 8-bit frames, measured by differencing two frames, follow too.
  const MicroscopeSimulator a(paper_optics(), flat_scene(part_at(0, 0, 30)));
  const MicroscopeSimulator b(paper_optics(), flat_scene(part_at(step_um, 0, 30)));
  cv::Mat fa, fb;
  a.render_view(0, {0, 0}, 0).convertTo(fa, CV_32F);
  b.render_view(0, {0, 0}, 0).convertTo(fb, CV_32F);
  EXPECT_NEAR(centroid(fb, kPlateGrey).x - centroid(fa, kPlateGrey).x, 0.1, 0.01);
}

TEST(SimRender, CentroidAgreesWithTheTruthInEveryView) {
  // A part without marking is symmetric: its grey-mass centroid is its centre.
  double worst = 0;
  for (const char* preset : {"paper", "realistic"})
    for (const auto& [x, y, angle] : {std::tuple{0.0, 0.0, 0.0}, {-250.0, 130.0, 33.0}, {410.0, -95.0, -71.5}}) {
      const MicroscopeSimulator sim(optics_preset(preset), flat_scene(part_at(x, y, angle, false)));
      const cv::Point2d stage(37.3, -12.9);
      const FrameTruth truth = sim.truth(stage);
      ASSERT_EQ(truth.objects.size(), 1u);
      for (int c = 0; c < 3; ++c) {
        const ViewTruth& v = truth.objects[0].views[size_t(c)];
        ASSERT_EQ(v.visibility, Visibility::full);
        const cv::Point2d got = centroid(sim.render_ideal(c, stage), kPlateGrey);
        EXPECT_NEAR(got.x, v.center_px.x, 0.02) << preset << " view " << c;
        EXPECT_NEAR(got.y, v.center_px.y, 0.02) << preset << " view " << c;
        worst = std::max(worst, cv::norm(got - v.center_px));
      }
    }
  std::printf("[ truth    ] worst centroid-to-truth distance %.5f px\n", worst);
}

TEST(SimRender, PartAngleAndSizeInTheViewMatchTheTruth) {
  // The body's second moments give its orientation and length in the view.
  const MicroscopeSimulator sim(optics_preset("realistic"), flat_scene(part_at(100, 50, 25, false)));
  const FrameTruth truth = sim.truth({0, 0});
  for (int c = 0; c < 3; ++c) {
    const cv::Mat img = sim.render_ideal(c, {0, 0}, false);
    cv::Mat dark = cv::max(kPlateGrey - img, 0.0);  // the dark body, not the bright leads
    const cv::Moments m = cv::moments(dark);
    const double angle = -0.5 * std::atan2(2 * m.mu11, m.mu20 - m.mu02) * 180 / CV_PI;  // ccw on screen
    EXPECT_NEAR(angle, truth.objects[0].views[size_t(c)].angle_deg, 0.2) << c;
  }
  EXPECT_NEAR(truth.objects[0].views[2].size_px.width, 1200 / (14.39 / 2.9996), 1e-9);
}

TEST(SimRender, PlateMovesWithTheStage) {
  Scene s;  // textured plate, nothing on it
  const MicroscopeSimulator sim(paper_optics(), s);
  // 10 px in the high view: the frame shifts by exactly 10 px.
  const double um_per_px = sim.optics().cameras[2].truth.um_per_px();
  const cv::Mat a = sim.render_ideal(2, {100.37, 0}), b = sim.render_ideal(2, {100.37 + 10 * um_per_px, 0});
  const cv::Mat diff = a(cv::Rect(0, 0, 600, 480)) - b(cv::Rect(10, 0, 600, 480));
  double mn, mx;
  cv::minMaxLoc(diff, &mn, &mx);
  EXPECT_LT(std::max(-mn, mx), 1e-3);
  // Same texture in every view at its own scale: the low view's centre patch,
  // magnified 3x, looks like the high view's centre.
  const cv::Mat lo = sim.render_ideal(0, {0, 0}), hi = sim.render_ideal(2, {0, 0});
  cv::Mat lo_big, hi_small;
  cv::resize(lo(cv::Rect(320 - 40, 240 - 30, 80, 60)), lo_big, {240, 180}, 0, 0, cv::INTER_CUBIC);
  cv::resize(hi(cv::Rect(320 - 120, 240 - 90, 240, 180)), hi_small, {80, 60}, 0, 0, cv::INTER_AREA);
  cv::resize(hi_small, hi_small, {240, 180}, 0, 0, cv::INTER_CUBIC);
  cv::Mat r;
  cv::matchTemplate(lo_big, hi_small, r, cv::TM_CCOEFF_NORMED);
  EXPECT_GT(r.at<float>(0, 0), 0.8);
}

TEST(SimRender, PlateHasTextureAtEveryZoomBelowThePartsContrast) {
  Scene s;
  const MicroscopeSimulator sim(paper_optics(), s);
  for (int c = 0; c < 3; ++c) {
    const cv::Mat img = sim.render_ideal(c, {0, 0});
    cv::Scalar mean, sd;
    cv::meanStdDev(img, mean, sd);
    // Fine detail: what a 2 px blur removes.
    cv::Mat smooth;
    cv::GaussianBlur(img, smooth, cv::Size(), 2.0);
    cv::Scalar fine_mean, fine;
    cv::meanStdDev(img - smooth, fine_mean, fine);
    std::printf("[ plate    ] view %d: mean %.1f, sd %.1f, fine sd %.2f\n", c, mean[0], sd[0], fine[0]);
    EXPECT_NEAR(mean[0], 150, 8);
    EXPECT_GT(sd[0], 8);
    EXPECT_LT(sd[0], 25);  // a part's top is 105 grey levels darker than the plate
    EXPECT_GT(fine[0], 1.5);
  }
}

TEST(SimRender, OutsideTheCachedTravelThePlateIsTheSame) {
  // The cache and the direct rendering are the same texture (up to 8-bit
  // rounding of the cache and interpolation).
  Scene cached, direct;
  direct.plate.cached_travel_um = 0;
  const MicroscopeSimulator a(optics_preset("realistic"), cached), b(optics_preset("realistic"), direct);
  for (int c = 0; c < 3; ++c) {
    const cv::Mat ia = a.render_ideal(c, {1234.5, -876.25}), ib = b.render_ideal(c, {1234.5, -876.25});
    cv::Scalar mean, sd;
    cv::meanStdDev(ia - ib, mean, sd);
    EXPECT_LT(std::abs(mean[0]), 0.1) << c;
    EXPECT_LT(sd[0], 1.2) << c;
  }
  // Far beyond the travel: still a plate, not a blank.
  cv::Scalar mean, sd;
  cv::meanStdDev(a.render_ideal(1, {25000, 40000}), mean, sd);
  EXPECT_GT(sd[0], 8);
}

TEST(SimRender, GripperStaysWithTheOpticsWhenTheStageMoves) {
  Scene s;
  s.plate.contrast_grey = 0;
  Gripper g;
  g.x_um = 200, g.y_um = 100, g.angle_deg = 0;  // jaws pointing right, their gap left of the tips
  s.gripper = g;
  const MicroscopeSimulator sim(paper_optics(), s);
  const cv::Mat a = sim.render_ideal(1, {0, 0}), b = sim.render_ideal(1, {700, -300});
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  const FrameTruth t = sim.truth({700, -300});
  ASSERT_EQ(t.objects.size(), 1u);
  EXPECT_EQ(t.objects[0].kind, "gripper");
  EXPECT_EQ(t.objects[0].world_um, cv::Point2d(200, 100));
  EXPECT_NEAR(t.objects[0].views[1].opening_px, g.opening_um / (14.39 / 1.5), 1e-9);
  // Its jaws' tips are at the truth's centre: the gap between them is plate.
  const cv::Point2d tip = t.objects[0].views[1].center_px;
  EXPECT_NEAR(a.at<float>(int(std::lround(tip.y)), int(std::lround(tip.x)) - 3), kPlateGrey, 1e-3);
  // with_objects moves it and keeps the plate.
  g.opening_um = 300;
  const MicroscopeSimulator moved = sim.with_objects({}, g);
  EXPECT_NEAR(moved.truth({0, 0}).objects[0].views[1].opening_px, 300 / (14.39 / 1.5), 1e-9);
  EXPECT_GT(cv::norm(moved.render_ideal(1, {0, 0}), a, cv::NORM_INF), 10);
}

}  // namespace
}  // namespace multiscope::sim
