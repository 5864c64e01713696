// The realistic preset's photometry and noise, and determinism.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "multiscope/sim/microscope.h"
#include "sim_helpers.h"

namespace multiscope::sim {
namespace {

using testing::flat_scene;
using testing::part_at;

Scene busy_scene(uint64_t seed) {
  Scene s;
  s.seed = seed;
  s.parts = {part_at(-300, 150, 20), part_at(500, -250, -35)};
  s.parts[1].spec.seed = 2;
  Gripper g;
  g.x_um = -900, g.y_um = -600, g.angle_deg = 10;
  s.gripper = g;
  return s;
}

bool same_bytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

class SimRealistic : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { sim_ = new MicroscopeSimulator(optics_preset("realistic"), busy_scene(9)); }
  static void TearDownTestSuite() { delete sim_; }
  static MicroscopeSimulator* sim_;
};
MicroscopeSimulator* SimRealistic::sim_ = nullptr;

TEST_F(SimRealistic, SameSeedAndFrameGiveTheSameBytes) {
  const MicroscopeSimulator other(optics_preset("realistic"), busy_scene(9));
  const cv::Point2d stage(321.5, -77.25);
  const std::vector<cv::Mat> a = sim_->render(stage, 17), b = other.render(stage, 17);
  ASSERT_EQ(a.size(), 3u);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(a[size_t(c)].type(), CV_8UC1);
    EXPECT_EQ(a[size_t(c)].size(), cv::Size(640, 480));
    EXPECT_TRUE(same_bytes(a[size_t(c)], b[size_t(c)])) << c;
  }
  // Render order does not matter: frame 17 after frame 3 is frame 17.
  (void)other.render(stage, 3);
  EXPECT_TRUE(same_bytes(other.render_view(1, stage, 17), a[1]));
}

TEST_F(SimRealistic, NoiseChangesWithFrameAndSeed) {
  const cv::Point2d stage(0, 0);
  const cv::Mat a = sim_->render_view(2, stage, 1), b = sim_->render_view(2, stage, 2);
  EXPECT_FALSE(same_bytes(a, b));
  // ... and only the noise: the difference of two frames is noise of the expected size.
  cv::Mat d;
  cv::subtract(a, b, d, cv::noArray(), CV_32F);
  cv::Scalar mean, sd;
  cv::meanStdDev(d, mean, sd);
  EXPECT_NEAR(mean[0], 0.0, 0.1);
  EXPECT_GT(sd[0], 2.0);  // sqrt(2) x (read 2.2, shot on ~60 grey levels)
  EXPECT_LT(sd[0], 5.0);
  const MicroscopeSimulator reseeded(optics_preset("realistic"), busy_scene(10));
  EXPECT_FALSE(same_bytes(reseeded.render_view(2, stage, 1), a));
  // The paper's rig is noise-free: frames do not change.
  const MicroscopeSimulator paper(paper_optics(), flat_scene(part_at(0, 0)));
  EXPECT_TRUE(same_bytes(paper.render_view(0, stage, 1), paper.render_view(0, stage, 99)));
}

TEST_F(SimRealistic, BrightnessDiffersPerCameraAsThePapersHistograms) {
  std::vector<double> means;
  for (int c = 0; c < 3; ++c) {
    const cv::Mat f = sim_->render_view(c, {0, 0}, 5);
    cv::Mat hist;
    const int channels[] = {0}, bins[] = {256};
    const float range[] = {0, 256};
    const float* ranges[] = {range};
    cv::calcHist(&f, 1, channels, cv::Mat(), hist, 1, bins, ranges);
    double mn, mx;
    cv::Point peak;
    cv::minMaxLoc(hist, &mn, &mx, nullptr, &peak);
    means.push_back(cv::mean(f)[0]);
    std::printf("[ histogram] view %d: mean %.1f, histogram peak at %d\n", c, means.back(), peak.y);
  }
  EXPECT_GT(means[0] - means[1], 20);
  EXPECT_GT(means[1] - means[2], 15);
  // Photometry off: the radiance itself, the same for the plate in every view.
  RenderOptions ideal;
  ideal.photometry = false, ideal.sensor = false;
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(cv::mean(sim_->render_view(c, {0, 0}, 5, ideal)(cv::Rect(560, 400, 80, 80)))[0], 150, 12);
}

TEST_F(SimRealistic, VignettingDarkensTheCorners) {
  RenderOptions no_noise;
  no_noise.sensor = false;
  Scene flat;
  flat.plate.contrast_grey = 0;
  const MicroscopeSimulator sim(optics_preset("realistic"), flat);
  const cv::Mat f = sim.render_view(2, {0, 0}, 0, no_noise);
  const double centre = cv::mean(f(cv::Rect(300, 220, 40, 40)))[0], corner = cv::mean(f(cv::Rect(0, 0, 40, 40)))[0];
  const CameraOptics& cam = sim.optics().cameras[2];
  EXPECT_NEAR(centre, cam.gain * 150 + cam.offset, 1.5);
  EXPECT_LT(corner, centre - 0.15 * cam.gain * 150);
}

TEST_F(SimRealistic, PeriodicNoiseIsAPeakInTheSpectrum) {
  RenderOptions no_noise;
  no_noise.sensor = false;
  Scene flat;
  flat.plate.contrast_grey = 0;
  const MicroscopeSimulator sim(optics_preset("realistic"), flat);
  cv::Mat f;
  sim.render_view(2, {0, 0}, 0, no_noise).convertTo(f, CV_32F);
  f -= cv::mean(f)[0];
  cv::Mat spec;
  cv::dft(f, spec, cv::DFT_COMPLEX_OUTPUT);
  // The high camera's first grating: 0.125 cycles/px vertically = bin 60 of 480 rows.
  const Grating& g = sim.optics().cameras[2].periodic[0];
  const int row = int(std::lround(g.frequency_cyc_per_px.y * 480));
  const cv::Vec2f peak = spec.at<cv::Vec2f>(row, 0), beside = spec.at<cv::Vec2f>(row + 7, 3);
  EXPECT_GT(cv::norm(peak), 50 * cv::norm(beside));
  EXPECT_NEAR(cv::norm(peak) / (640 * 480 / 2.0), g.amplitude, 0.3);  // amplitude in grey levels
}

TEST_F(SimRealistic, DepthOfFieldBlursTheHigherZoomsMoreForATallPart) {
  PlacedPart tall = part_at(0, 0, 15);
  tall.spec.height_um = 600;
  const MicroscopeSimulator sim(optics_preset("realistic"), flat_scene(tall));
  PlacedPart thin = tall;
  thin.spec.height_um = 0;
  const MicroscopeSimulator flat_part(optics_preset("realistic"), flat_scene(thin));
  // Sharpness: gradient energy of the defocused render over the in-focus one.
  auto energy = [](const cv::Mat& img) {
    cv::Mat gx, gy;
    cv::Sobel(img, gx, CV_32F, 1, 0);
    cv::Sobel(img, gy, CV_32F, 0, 1);
    return cv::sum(gx.mul(gx) + gy.mul(gy))[0];
  };
  std::vector<double> kept;
  for (int c = 0; c < 3; ++c) {
    const double sharp = energy(sim.render_ideal(c, {0, 0}, false));
    kept.push_back(energy(sim.render_ideal(c, {0, 0}, true)) / sharp);
    std::printf("[ defocus  ] view %d: blur sigma %.2f px, gradient energy kept %.3f\n", c,
                sim.optics().cameras[size_t(c)].defocus_sigma_px(600), kept.back());
    // A part at the focus height stays sharp.
    EXPECT_NEAR(energy(flat_part.render_ideal(c, {0, 0}, true)) / sharp, 1.0, 1e-6);
  }
  EXPECT_GT(kept[0], kept[1]);
  EXPECT_GT(kept[1], kept[2]);
  EXPECT_LT(kept[2], 0.5);
  // Defocus spreads the part but does not move it.
  const cv::Point2d blurred = testing::centroid(sim.render_ideal(2, {0, 0}, true), 150);
  const cv::Point2d sharp = testing::centroid(sim.render_ideal(2, {0, 0}, false), 150);
  EXPECT_LT(cv::norm(blurred - sharp), 0.05);
}

}  // namespace
}  // namespace multiscope::sim
