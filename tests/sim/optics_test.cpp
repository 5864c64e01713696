#include "multiscope/sim/optics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::sim {
namespace {

TEST(SimOptics, PaperIsThreeCoaxialIdealCameras) {
  const OpticsPreset p = optics_preset("paper");
  ASSERT_EQ(p.cameras.size(), 3u);
  const double zooms[] = {1.0, 1.5, 3.0};
  for (size_t i = 0; i < 3; ++i) {
    const CameraOptics& c = p.cameras[i];
    EXPECT_EQ(c.truth.size_px, cv::Size(640, 480));
    EXPECT_DOUBLE_EQ(c.truth.zoom, zooms[i]);
    EXPECT_NEAR(c.truth.um_per_px(), 14.39 / zooms[i], 1e-12);
    EXPECT_NEAR(c.truth.rotation_deg(), 0.0, 1e-12);
    EXPECT_EQ(c.truth.center_px(), cv::Point2d(319.5, 239.5));
    EXPECT_EQ(c.gain, 1.0);
    EXPECT_EQ(c.offset, 0.0);
    EXPECT_EQ(c.vignetting, 0.0);
    EXPECT_TRUE(c.periodic.empty());
    EXPECT_EQ(c.read_noise_sigma, 0.0);
    EXPECT_EQ(c.shot_noise, 0.0);
    EXPECT_EQ(c.defocus_sigma_px(1000.0), 0.0);  // infinite depth of field
  }
  // Table 3: 1000 um is 69.5 px in the low-zoom view.
  EXPECT_NEAR(1000.0 / p.cameras[0].truth.um_per_px(), 69.5, 0.01);
}

TEST(SimOptics, RealisticIsARealRigAroundTheSameNominalOne) {
  const OpticsPreset r = optics_preset("realistic");
  ASSERT_EQ(r.cameras.size(), 3u);
  const CameraOptics& ref = r.cameras[2];  // the world origin is the high-zoom centre
  EXPECT_EQ(ref.truth.center_px(), cv::Point2d(319.5, 239.5));
  EXPECT_NEAR(ref.truth.rotation_deg(), 0.0, 1e-12);
  const double nominal[] = {1.0, 1.5, 3.0};
  for (size_t i = 0; i < 3; ++i) {
    const CameraOptics& c = r.cameras[i];
    const double actual_zoom = 14.39 / c.truth.um_per_px();
    EXPECT_NEAR(actual_zoom / nominal[i], 1.0, 0.005);  // a little off nominal
    EXPECT_LE(std::abs(c.truth.rotation_deg()), 1.0);
    EXPECT_LE(cv::norm(c.truth.center_px() - cv::Point2d(319.5, 239.5)), 6.0);
    EXPECT_GT(c.read_noise_sigma, 0);
    EXPECT_GT(c.shot_noise, 0);
    EXPECT_GT(c.vignetting, 0);
    EXPECT_FALSE(c.periodic.empty());
    EXPECT_TRUE(std::isfinite(c.depth_of_field_um));
    if (i > 0) {
      // Higher zoom: less light, shallower depth of field.
      EXPECT_LT(c.gain, r.cameras[i - 1].gain);
      EXPECT_LT(c.depth_of_field_um, r.cameras[i - 1].depth_of_field_um);
      EXPECT_GT(c.defocus_sigma_px(300), r.cameras[i - 1].defocus_sigma_px(300));
    }
  }
  EXPECT_NE(r.cameras[1].truth.um_per_px(), 14.39 / 1.5);  // e.g. 1.5025 instead of 1.5
  EXPECT_GT(std::abs(r.cameras[0].truth.rotation_deg()), 0.1);
  EXPECT_GT(cv::norm(r.cameras[0].truth.center_px() - cv::Point2d(319.5, 239.5)), 1.0);
  EXPECT_NO_THROW(validate(r));
}

TEST(SimOptics, DefocusFollowsTheDepthOfField) {
  CameraOptics c;
  c.depth_of_field_um = 200, c.focus_z_um = 50;
  EXPECT_DOUBLE_EQ(c.defocus_sigma_px(50), 0.0);
  EXPECT_DOUBLE_EQ(c.defocus_sigma_px(150), 1.0);  // half the depth of field away: 1 px
  EXPECT_DOUBLE_EQ(c.defocus_sigma_px(-150), 2.0);
}

TEST(SimOptics, BadInputIsAnInputError) {
  EXPECT_THROW(optics_preset("fancy"), InputError);
  EXPECT_THROW(optics_preset(""), InputError);
  auto broken = [](auto change) {
    OpticsPreset p = paper_optics();
    change(p.cameras[1]);
    return p;
  };
  EXPECT_THROW(validate(OpticsPreset{"none", {}}), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.truth.size_px = {0, 480}; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.truth.size_px = {640, -1}; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.truth.px_from_um = cv::Matx23d::zeros(); })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.truth.px_from_um(0, 2) = NAN; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.truth.name = "low"; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.gain = 0; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.gain = -1; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.vignetting = 1; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.periodic = {{1, {0.6, 0}, 0}}; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.periodic = {{-1, {0.1, 0}, 0}}; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.read_noise_sigma = -0.1; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.shot_noise = NAN; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.depth_of_field_um = 0; })), InputError);
  EXPECT_THROW(validate(broken([](CameraOptics& c) { c.focus_z_um = INFINITY; })), InputError);
  try {
    validate(broken([](CameraOptics& c) { c.gain = 0; }));
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'mid'"), std::string::npos) << e.what();  // names the camera
  }
}

}  // namespace
}  // namespace multiscope::sim
