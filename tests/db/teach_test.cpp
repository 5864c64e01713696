// Teaching from one ROI in one view: models for every view, which find the
// part where the simulator says it is.
#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/imgproc.hpp>

#include "db_test_util.h"
#include "multiscope/common/error.h"
#include "multiscope/db/teach_part.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/match/ncc_search.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/microscope.h"

namespace multiscope::db {
namespace {

struct Rig {
  sim::MicroscopeSimulator sim;
  std::vector<filter::Pipeline> pipelines;
  Rig(const std::string& optics, sim::Scene scene) : sim(sim::optics_preset(optics), std::move(scene)) {
    for (const auto& c : rig::rig_preset(optics).cameras) pipelines.push_back(filter::Pipeline::parse(c.pipeline));
  }
  // As the tracker sees them: through each camera's pipeline.
  std::vector<cv::Mat> frames(cv::Point2d stage, uint64_t i) {
    std::vector<cv::Mat> f = sim.render(stage, i);
    for (size_t v = 0; v < f.size(); ++v) f[v] = pipelines[v].apply(f[v]);
    return f;
  }
};

sim::Scene turned_ic() {
  sim::Scene s = sim::default_scene(4);
  s.parts[0].x_um = 150, s.parts[0].y_um = -100, s.parts[0].angle_deg = 25;
  return s;
}

// The part's outline (body and leads) in view v's pixels, from the truth.
cv::RotatedRect outline_px(const sim::FrameTruth& t, const sim::PartSpec& spec, size_t v) {
  const sim::ViewTruth& vt = t.objects[0].views[v];
  const double s = t.views[v].um_per_px();
  return cv::RotatedRect(cv::Point2f(float(vt.center_px.x), float(vt.center_px.y)),
                         cv::Size2f(float(spec.length_um / s), float((spec.width_um + 2 * spec.lead_length_um) / s)),
                         float(-vt.angle_deg));
}

// Every view's model, searched over the whole of a fresh frame at any angle,
// puts the part's centre within tol_px of the truth and its angle within 0.5 deg.
void expect_found_everywhere(const TaughtModels& m, Rig& rig, cv::Point2d stage, uint64_t frame, double tol_px,
                             const std::string& what) {
  const auto frames = rig.frames(stage, frame);
  const sim::FrameTruth truth = rig.sim.truth(stage, frame);
  ASSERT_EQ(m.views.size(), frames.size()) << what;
  for (const ViewModel& vm : m.views) {
    const size_t v = size_t(vm.view_index);
    const match::NccModel model = match::NccModel::deserialize(vm.model_file);
    const auto found = testing::best_match(model, frames[v]);
    ASSERT_TRUE(found) << what << ", view " << vm.view_name;
    const cv::Point2d c = testing::part_center(*found, vm.center_offset_px);
    const double err = cv::norm(c - truth.objects[0].views[v].center_px);
    std::cout << "[ figures  ] " << what << ", view " << vm.view_name << ": error " << err << " px, score "
              << found->score << "\n";
    EXPECT_LT(err, tol_px) << what << ", view " << vm.view_name << " found " << c << " truth "
                           << truth.objects[0].views[v].center_px;
    double turn = m.angle_deg + found->angle_deg - truth.objects[0].angle_deg;
    turn = std::remainder(turn, 360.0);
    EXPECT_LT(std::abs(turn), 0.5) << what << ", view " << vm.view_name;
  }
}

void teach_from_each_view(const std::string& optics) {
  Rig rig(optics, turned_ic());
  const auto frames = rig.frames({0, 0}, 0);
  const sim::FrameTruth truth = rig.sim.truth({0, 0}, 0);
  const sim::PartSpec& spec = rig.sim.scene().parts[0].spec;
  for (size_t v = 0; v < frames.size(); ++v) {
    const TaughtModels m = teach_from_view("IC", frames, rig.sim.true_views(), int(v), outline_px(truth, spec, v),
                                           {spec.length_um, spec.width_um});
    ASSERT_EQ(m.views.size(), 3u) << "taught from view " << v;
    EXPECT_NEAR(m.angle_deg, 25, 0.01);
    for (size_t i = 0; i < 3; ++i) EXPECT_EQ(m.views[i].view_index, int(i));
    expect_found_everywhere(m, rig, {120, -60}, 5, 0.5, optics + ", taught in view " + std::to_string(v));
  }
}

TEST(TeachFromOneView, ModelsForAllViewsFindThePartOnPaper) { teach_from_each_view("paper"); }

// The realistic rig with its calibrated (true) geometry, through its pipelines.
TEST(TeachFromOneView, ModelsForAllViewsFindThePartOnTheRealisticRig) { teach_from_each_view("realistic"); }

// The CLI's form: a whole-pixel rectangle in the high zoom around the IC at
// the origin (250 x 158 px of body and leads; the ROI is centred on it).
TEST(TeachFromOneView, APixelRectangleInTheHighZoomTeachesEveryView) {
  Rig rig("paper", sim::default_scene(2));
  const auto frames = rig.frames({0, 0}, 0);
  const TaughtModels m =
      teach_from_view("IC", frames, rig.sim.true_views(), 2, parse_roi("190,160,260,160"), {1200, 600});
  ASSERT_EQ(m.views.size(), 3u);
  EXPECT_EQ(m.views[2].model_size_px.width, 260);
  expect_found_everywhere(m, rig, {-400, 250}, 1, 0.5, "pixel ROI in the high zoom");
}

// A part taught with a scale range keeps it: every stored model file holds
// it, the tracker's target searches it, and a bad range is refused before
// anything is taught.
TEST(TeachFromOneView, ModelsKeepTheirScaleRange) {
  Rig rig("paper", sim::default_scene(2));
  const auto frames = rig.frames({0, 0}, 0);
  const auto views = rig.sim.true_views();
  const TaughtModels m = teach_from_view("IC", frames, views, 2, parse_roi("190,160,260,160"), {1200, 600}, {0.9, 1.1});
  ASSERT_EQ(m.views.size(), 3u);
  Part part;
  part.name = "IC";
  part.size_um = {1200, 600};
  part.models = m;
  const track::TargetModel t = to_target_model(part, views);
  for (const auto& model : t.per_view) {
    ASSERT_TRUE(model);
    EXPECT_DOUBLE_EQ(model->options().scales.min, 0.9);
    EXPECT_DOUBLE_EQ(model->options().scales.max, 1.1);
  }
  // The high zoom's model finds the part in a frame zoomed by 1.04 about its centre, at that scale.
  const cv::Mat high = frames[2];
  cv::Mat zoomed;
  cv::warpAffine(high, zoomed, cv::getRotationMatrix2D(cv::Point2f(319.5f, 239.5f), 0.0, 1.04), high.size(),
                 cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  match::SearchOptions so;
  so.angles = {-180, 180};
  so.scales = {0.9, 1.1};
  const auto found = match::find_matches(*t.per_view[2], zoomed, so);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].scale, 1.04, 0.001 * 1.04);
  EXPECT_THROW(teach_from_view("IC", frames, views, 2, parse_roi("190,160,260,160"), {1200, 600}, {1.1, 0.9}),
               InputError);
}

TEST(TeachFromOneView, AnRoiOutsideTheViewIsRefused) {
  Rig rig("paper", sim::default_scene(2));
  const auto frames = rig.frames({0, 0}, 0);
  const auto views = rig.sim.true_views();
  for (const std::string roi : {"600,400,100,100", "-5,10,40,40", "0,0,640,480,10"}) {
    try {
      teach_from_view("IC", frames, views, 0, parse_roi(roi), {1200, 600});
      ADD_FAILURE() << roi << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("outside view low"), std::string::npos) << e.what();
    }
  }
  // Up to the image's edge is inside (the region is too large for the
  // higher zooms: the low zoom alone gets a model).
  EXPECT_EQ(teach_from_view("IC", frames, views, 0, parse_roi("1,1,638,478"), {1200, 600}).views.size(), 1u);
  EXPECT_THROW(teach_from_view("IC", frames, views, 3, parse_roi("10,10,40,40"), {1200, 600}), InputError);
  EXPECT_THROW(teach_from_view("IC", {frames[0]}, views, 0, parse_roi("10,10,40,40"), {1200, 600}), InputError);
}

TEST(ParseRoi, RectanglesAndTurnedRectangles) {
  const cv::RotatedRect r = parse_roi("10,20,31,41");
  EXPECT_EQ(r.center, cv::Point2f(25, 40));
  EXPECT_EQ(r.size, cv::Size2f(31, 41));
  EXPECT_EQ(r.angle, 0);
  const cv::RotatedRect t = parse_roi("10.5, 20,30,40,15");
  EXPECT_FLOAT_EQ(t.center.x, 25.0f);
  EXPECT_FLOAT_EQ(t.angle, -15.0f);  // counter-clockwise on screen = RotatedRect's -15
  for (const std::string bad :
       {"", "1,2,3", "1,2,3,4,5,6", "a,b,c,d", "1,2,0,4", "1,2,3,-4", "1,2,3,4,", "1,2,3,4x", "1,2,nan,4"})
    EXPECT_THROW(parse_roi(bad), InputError) << "'" << bad << "'";
}

TEST(RegionMapping, ThereAndBackThroughARotatedView) {
  const auto v = geometry::ViewGeometry::from_parameters("v", 1.5, {640, 480}, 9.6, 3.0, {300.2, 250.7});
  const cv::RotatedRect um(cv::Point2f(120, -80), cv::Size2f(1200, 760), -25);
  const cv::RotatedRect px = region_um_to_px(v, um);
  EXPECT_NEAR(px.size.width, 1200 / 9.6, 1e-3);
  EXPECT_NEAR(-px.angle, 25 + 3.0, 1e-3);  // ccw: the part's 25 plus the view's 3
  const cv::RotatedRect back = region_px_to_um(v, px);
  EXPECT_NEAR(back.center.x, 120, 1e-3);
  EXPECT_NEAR(back.center.y, -80, 1e-3);
  EXPECT_NEAR(back.size.width, 1200, 1e-2);
  EXPECT_NEAR(back.size.height, 760, 1e-2);
  EXPECT_NEAR(std::remainder(back.angle + 25, 360.0), 0, 1e-3);
}

}  // namespace
}  // namespace multiscope::db
