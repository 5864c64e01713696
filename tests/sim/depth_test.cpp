// The simulator in z: the stage's z moves the plate and what lies on it
// under focal planes fixed to the optics; every surface (plate, IC top,
// leads, gripper) is blurred by its own distance to each view's focal plane;
// the truth records every surface's height.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/sim/defocus.h"
#include "multiscope/sim/microscope.h"
#include "sim_helpers.h"

namespace multiscope::sim {
namespace {

// Gradient energy of a region of an ideal render: how sharp it is.
double energy(const cv::Mat& img, const cv::Rect& r) {
  cv::Mat gx, gy;
  cv::Sobel(img(r), gx, CV_32F, 1, 0);
  cv::Sobel(img(r), gy, CV_32F, 0, 1);
  return cv::sum(gx.mul(gx) + gy.mul(gy))[0];
}

// The pixels of view `v` inside the IC's top (shrunk), a strip along its
// leads' outer half (away from the body's edge, whose blur would reach in)
// and a patch of plate far from it, for a part at the origin, angle 0.
struct Regions {
  cv::Rect top, leads, plate;
};
Regions regions(const MicroscopeSimulator& s, int v) {
  const geometry::ViewGeometry g = s.true_views()[size_t(v)];  // a copy: true_views() returns by value
  auto px_rect = [&](double x0, double y0, double x1, double y1) {
    const cv::Point2d a = g.to_px({x0, y0}), b = g.to_px({x1, y1});
    return cv::Rect(cv::Point(int(std::min(a.x, b.x)), int(std::min(a.y, b.y))),
                    cv::Point(int(std::max(a.x, b.x)), int(std::max(a.y, b.y))));
  };
  return {px_rect(-400, -200, 400, 200), px_rect(-560, 330, 560, 378), px_rect(-1400, -1050, -900, -750)};
}

TEST(SimDepth, AtStageZZeroARenderIsTheOneWithoutZ) {
  Scene sc = default_scene(2);
  sc.gripper = Gripper{};
  for (const char* preset : {"paper", "realistic"}) {
    const MicroscopeSimulator s(optics_preset(preset), sc);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(cv::norm(s.render_view(c, cv::Point3d(100, -50, 0), 9), s.render_view(c, {100, -50}, 9), cv::NORM_INF),
                0);
    }
  }
}

TEST(SimDepth, EachSurfaceIsSharpestWhereTheStageBringsItToTheFocalPlane) {
  const MicroscopeSimulator s(optics_preset("realistic"), testing::flat_scene(testing::part_at(0, 0)));
  Scene textured = default_scene(4);  // the plate's texture, for the plate's own focus
  const MicroscopeSimulator t(optics_preset("realistic"), textured);
  const int v = 2;  // the high zoom: 250 um depth of field
  const Regions r = regions(s, v);
  auto best_z = [&](const MicroscopeSimulator& sim, const cv::Rect& where) {
    double best = -1, at = NAN;
    for (double z = -200; z <= 500; z += 10) {
      const double e = energy(sim.render_ideal(v, cv::Point3d(0, 0, z)), where);
      if (e > best) best = e, at = z;
    }
    return at;
  };
  EXPECT_EQ(best_z(s, r.top), 300);    // the IC's top, 300 um above the plate
  EXPECT_EQ(best_z(s, r.leads), 100);  // its leads, at a third of that
  EXPECT_EQ(best_z(t, r.plate), 0);    // the plate itself
}

TEST(SimDepth, BlurFollowsEachSurfacesDistanceToTheFocalPlane) {
  const MicroscopeSimulator s(optics_preset("realistic"), testing::flat_scene(testing::part_at(0, 0)));
  const int v = 2;
  const Regions r = regions(s, v);
  // In focus, the top is the sharp render; 125 um away (half the depth of
  // field) it is blurred by 1 px, the same either side.
  const cv::Mat sharp = s.render_ideal(v, cv::Point3d(0, 0, 300), false);
  const cv::Mat focused = s.render_ideal(v, cv::Point3d(0, 0, 300), true);
  EXPECT_LT(cv::norm(focused(r.top), sharp(r.top), cv::NORM_INF), 1e-3);
  const double above = energy(s.render_ideal(v, cv::Point3d(0, 0, 175)), r.top);
  const double below = energy(s.render_ideal(v, cv::Point3d(0, 0, 425)), r.top);
  EXPECT_NEAR(above / below, 1.0, 1e-3);
  cv::Mat blurred;
  sharp.copyTo(blurred);
  defocus_blur(blurred, 1.0, cv::BORDER_REFLECT);
  const cv::Rect inner(r.top.x + 10, r.top.y + 10, r.top.width - 20, r.top.height - 20);
  EXPECT_LT(cv::norm(s.render_ideal(v, cv::Point3d(0, 0, 175))(inner), blurred(inner), cv::NORM_INF), 0.5);
  // The low zoom (1800 um) barely changes over the same move.
  const Regions rl = regions(s, 0);
  const double lo_near = energy(s.render_ideal(0, cv::Point3d(0, 0, 300)), rl.top);
  const double lo_far = energy(s.render_ideal(0, cv::Point3d(0, 0, 175)), rl.top);
  EXPECT_GT(lo_far / lo_near, 0.9);
  EXPECT_LT(above / energy(sharp, r.top), 0.7);
}

TEST(SimDepth, TheStagesZDoesNotMoveAnythingSideways) {
  const MicroscopeSimulator s(optics_preset("realistic"), testing::flat_scene(testing::part_at(0, 0, 0, false)));
  for (int v = 0; v < 3; ++v) {
    const cv::Point2d a = testing::centroid(s.render_ideal(v, cv::Point3d(0, 0, 0)), 150);
    const cv::Point2d b = testing::centroid(s.render_ideal(v, cv::Point3d(0, 0, 450)), 150);
    EXPECT_LT(cv::norm(a - b), 0.01) << v;
  }
}

TEST(SimDepth, TheGripperHangsFromTheManipulatorAndTheStagesZDoesNotFocusIt) {
  Scene sc;
  sc.plate.contrast_grey = 0;
  sc.gripper = Gripper{};
  const MicroscopeSimulator s(optics_preset("realistic"), sc);
  // (A flat plate blurred is the same plate, to float rounding.)
  for (int v = 0; v < 3; ++v)
    EXPECT_LT(
        cv::norm(s.render_ideal(v, cv::Point3d(0, 0, 0)), s.render_ideal(v, cv::Point3d(0, 0, 400)), cv::NORM_INF),
        1e-3)
        << v;
}

TEST(SimDepth, ALiftedPartIsInFocusAtItsBasePlusItsHeight) {
  PlacedPart p = testing::part_at(0, 0);
  p.z_um = 200;
  const MicroscopeSimulator s(optics_preset("realistic"), testing::flat_scene(p));
  const Regions r = regions(s, 2);
  const cv::Mat sharp = s.render_ideal(2, cv::Point3d(0, 0, 500), false);
  EXPECT_LT(cv::norm(s.render_ideal(2, cv::Point3d(0, 0, 500))(r.top), sharp(r.top), cv::NORM_INF), 1e-3);
}

TEST(SimDepth, TruthRecordsEverySurfacesHeightAndBlur) {
  Scene sc = default_scene(1);
  sc.parts[0].z_um = 40;
  sc.gripper = Gripper{};
  const MicroscopeSimulator s(optics_preset("realistic"), sc);
  const FrameTruth t = s.truth(cv::Point3d(10, 20, 120), 3);
  EXPECT_EQ(t.stage_z_um, 120);
  EXPECT_EQ(t.plate_z_um, -120);
  ASSERT_EQ(t.focus_z_um.size(), 3u);
  ASSERT_EQ(t.depth_of_field_um.size(), 3u);
  EXPECT_EQ(t.depth_of_field_um[2], 250);
  const ObjectTruth& ic = t.objects[0];
  ASSERT_EQ(ic.surfaces.size(), 2u);
  EXPECT_EQ(ic.surfaces[0].name, "top");
  EXPECT_DOUBLE_EQ(ic.surfaces[0].height_um, 340);
  EXPECT_DOUBLE_EQ(ic.surfaces[0].z_um, 220);  // 340 above a plate at -120
  EXPECT_EQ(ic.surfaces[1].name, "leads");
  EXPECT_DOUBLE_EQ(ic.surfaces[1].height_um, 140);
  for (int v = 0; v < 3; ++v)
    EXPECT_DOUBLE_EQ(ic.surfaces[0].blur_px[size_t(v)], s.optics().cameras[size_t(v)].defocus_sigma_px(220));
  const ObjectTruth& g = t.objects[1];
  ASSERT_EQ(g.surfaces.size(), 1u);
  EXPECT_EQ(g.surfaces[0].name, "jaws");
  EXPECT_DOUBLE_EQ(g.surfaces[0].z_um, 150);       // where it hangs
  EXPECT_DOUBLE_EQ(g.surfaces[0].height_um, 270);  // above the lowered plate
  // And through JSON.
  const nlohmann::json j = t;
  const FrameTruth back = j.get<FrameTruth>();
  EXPECT_EQ(back.stage_z_um, 120);
  EXPECT_EQ(back.plate_z_um, -120);
  EXPECT_EQ(back.depth_of_field_um, t.depth_of_field_um);
  ASSERT_EQ(back.objects[0].surfaces.size(), 2u);
  EXPECT_EQ(back.objects[0].surfaces[1].name, "leads");
  EXPECT_DOUBLE_EQ(back.objects[0].surfaces[1].z_um, ic.surfaces[1].z_um);
  EXPECT_EQ(back.objects[0].surfaces[0].blur_px, ic.surfaces[0].blur_px);
  // The paper rig's infinite depth of field is null in JSON and infinite again.
  const MicroscopeSimulator paper(optics_preset("paper"), sc);
  const nlohmann::json jp = paper.truth({0, 0});
  EXPECT_TRUE(jp["depth_of_field_um"][0].is_null());
  EXPECT_TRUE(std::isinf(jp.get<FrameTruth>().depth_of_field_um[0]));
}

TEST(SimDepth, TheDefocusKernelHasTheVarianceItShouldAtEverySize) {
  for (double sigma : {0.1, 0.3, 0.6, 1.0, 1.49, 1.6, 2.4, 5.0}) {
    const std::vector<float> k = defocus_kernel(sigma);
    const int r = int(k.size() / 2);
    double sum = 0, var = 0;
    for (int i = -r; i <= r; ++i) sum += k[size_t(i + r)], var += i * i * double(k[size_t(i + r)]);
    EXPECT_NEAR(sum, 1.0, 1e-6) << sigma;
    // The discrete Gaussian, cut where its taps fall below 1e-4, keeps 99 %
    // of it; the sampled one, cut at 3 sigma, 97 %.
    EXPECT_NEAR(var / (sigma * sigma), 1.0, sigma > 1.5 ? 0.035 : 0.012) << sigma;
  }
  EXPECT_EQ(defocus_radius_px(0.04), 0);
}

TEST(SimDepth, BadHeightsAreInputErrors) {
  Scene sc = default_scene(1);
  sc.parts[0].spec.lead_height_fraction = 1.5;
  EXPECT_THROW(validate(sc), InputError);
  sc = default_scene(1);
  sc.parts[0].z_um = NAN;
  EXPECT_THROW(validate(sc), InputError);
  const MicroscopeSimulator s(optics_preset("paper"), default_scene(1));
  EXPECT_THROW(s.render_view(0, cv::Point3d(0, 0, INFINITY), 1), InputError);
}

}  // namespace
}  // namespace multiscope::sim
