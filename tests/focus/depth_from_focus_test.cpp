// Depth from focus and the all-in-focus image: a synthetic stack with two
// depths, and a z sweep of the simulator (the IC's top and the plate against
// the truth); bad stacks refused.
#include "multiscope/focus/depth_from_focus.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "focus_rig.h"
#include "multiscope/common/error.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::focus {
namespace {

using testing::FocusRig;

TEST(DepthFromFocus, TwoDepthsAndTheirAllInFocusImage) {
  // The left half is sharpest in frame 2 (z 20), the right in frame 5 (z 50):
  // blur sigma grows with the distance to each half's focus.
  const cv::Mat tex = image::random_texture({200, 120}, 2, 0.8, 20, 235);
  FocusStack st;
  for (int k = 0; k < 8; ++k) {
    cv::Mat left, right, f(tex.size(), CV_8U);
    cv::GaussianBlur(tex, left, {}, 0.3 + 0.6 * std::abs(k - 2));
    cv::GaussianBlur(tex, right, {}, 0.3 + 0.6 * std::abs(k - 5));
    left(cv::Rect(0, 0, 100, 120)).copyTo(f(cv::Rect(0, 0, 100, 120)));
    right(cv::Rect(100, 0, 100, 120)).copyTo(f(cv::Rect(100, 0, 100, 120)));
    st.z_um.push_back(10.0 * k);
    st.frames.push_back(f);
  }
  const DepthMap m = depth_from_focus(st);
  cv::Mat left_mask = cv::Mat::zeros(tex.size(), CV_8U), right_mask = left_mask.clone();
  left_mask(cv::Rect(10, 10, 80, 100)) = 255;
  right_mask(cv::Rect(110, 10, 80, 100)) = 255;
  EXPECT_NEAR(median_height_um(m, left_mask), 20, 1.0);
  EXPECT_NEAR(median_height_um(m, right_mask), 50, 1.0);
  // The all-in-focus image is the sharp texture on both sides.
  cv::Mat sharp_left, sharp_right;
  cv::GaussianBlur(tex, sharp_left, {}, 0.3);
  const cv::Rect l(10, 10, 80, 100), r(110, 10, 80, 100);
  EXPECT_LT(cv::norm(m.all_in_focus(l), sharp_left(l), cv::NORM_L1) / l.area(), 1.0);
  EXPECT_LT(cv::norm(m.all_in_focus(r), sharp_left(r), cv::NORM_L1) / r.area(), 1.0);
  EXPECT_GT(cv::mean(m.confidence(l))[0], 0.5);
}

TEST(DepthFromFocus, BadStacksAreInputErrors) {
  FocusStack st;
  EXPECT_THROW(depth_from_focus(st), InputError);
  const cv::Mat a(20, 20, CV_8U, cv::Scalar(1));
  st.frames = {a, a, a};
  st.z_um = {0, 1, 1};
  EXPECT_THROW(depth_from_focus(st), InputError);  // z not ascending
  st.z_um = {0, 1, 2};
  st.frames[2] = cv::Mat(21, 20, CV_8U);
  EXPECT_THROW(depth_from_focus(st), InputError);  // sizes
  st.frames[2] = a;
  DepthOptions o;
  o.window_px = 4;
  EXPECT_THROW(depth_from_focus(st, o), InputError);
  EXPECT_NO_THROW(depth_from_focus(st));
}

TEST(DepthFromFocus, ASweepMeasuresTheIcTopAndThePlate) {
  sim::Scene sc = sim::default_scene(8);
  sc.parts[0].angle_deg = 20;
  const sim::MicroscopeSimulator s(sim::optics_preset("realistic"), sc);
  FocusRig w(s, -150.0, -1000);  // room below the plate's focus (z 0) to bracket it
  std::vector<double> z;
  for (double v = -150; v <= 450; v += 25) z.push_back(v);
  double t = 0;
  const std::vector<FocusStack> stacks = sweep_stacks(w.io, z, {}, &t);
  ASSERT_EQ(stacks.size(), 3u);
  ASSERT_EQ(stacks[2].frames.size(), z.size());
  const DepthMap m = depth_from_focus(stacks[2]);
  // The top, shrunk away from its edges; the plate, away from the part.
  const geometry::ViewGeometry high = s.true_views()[2];  // a copy: true_views() returns by value
  const auto top = target_regions({high}, {0, 0}, 20, {1200, 600}, 0.7)[0];
  const auto part = target_regions({high}, {0, 0}, 20, {1500, 1000}, 1.0)[0];
  ASSERT_TRUE(top && part);
  cv::Mat plate;
  cv::bitwise_not(part->mask, plate);
  const double top_um = surface_height_um(stacks[2], *top), plate_um = surface_height_um(stacks[2], {{}, plate});
  const double top_px = median_height_um(m, top->mask), plate_px = median_height_um(m, plate);
  std::printf(
      "[ figures  ] depth from focus, high zoom, %zu frames (%.1f s): IC top %.2f um (truth 300), plate %.2f um "
      "(truth 0); medians of the height map %.2f and %.2f um\n",
      z.size(), t, top_um, plate_um, top_px, plate_px);
  EXPECT_NEAR(top_um, 300, 10);
  EXPECT_NEAR(plate_um, 0, 10);
  // Pixel by pixel too, within 20 um (a featureless pixel's peak is noise).
  EXPECT_NEAR(top_px, 300, 20);
  EXPECT_NEAR(plate_px, 0, 20);
  // Sharper in both places than any single frame is in either.
  const double aif_top = sharpness(m.all_in_focus, Measure::tenengrad, *top);
  const double aif_plate = sharpness(m.all_in_focus, Measure::tenengrad, {{}, plate});
  for (const cv::Mat& f : stacks[2].frames) {
    const double ft = sharpness(f, Measure::tenengrad, *top), fp = sharpness(f, Measure::tenengrad, {{}, plate});
    EXPECT_FALSE(ft >= aif_top && fp >= aif_plate);
  }
  EXPECT_THROW(sweep_stacks(w.io, {-2000, 0, 10}), InputError);  // below the travel
}

}  // namespace
}  // namespace multiscope::focus
