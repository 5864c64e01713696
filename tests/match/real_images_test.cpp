// Real images unpacked from Debian packages by scripts/fetch-test-data.sh
// (`make testdata`); nothing of them is committed. Each test skips, saying so,
// when its images are absent.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "common/testdata.h"
#include "multiscope/image/grey.h"
#include "multiscope/match/ncc_search.h"

namespace multiscope::match {
namespace {

namespace fs = std::filesystem;

constexpr AngleRange kFullCircle{-180.0, 180.0};
constexpr double kPi = 3.14159265358979323846;

const char* kItk = "usr/share/doc/insighttoolkit5-examples/examples/Data";
const char* kSkimage = "usr/lib/python3/dist-packages/skimage/data";

using testing::read_testdata_or_empty;
using testing::testdata_root;
cv::Mat read_or_empty(const char* dir, const char* name) { return read_testdata_or_empty(dir, name); }

double angle_error(double a, double b) { return std::abs(wrap_deg(a - b)); }

Match best_match(const NccModel& model, const cv::Mat& scene, const SearchOptions& so) {
  const auto found = find_matches(model, scene, so);
  EXPECT_EQ(found.size(), 1u);
  return found.empty() ? Match{-1e9, -1e9, 0, 0, 0} : found[0];
}

// ---------------------------------------------------------------------------
// ITK's registration examples (fixed: Border20; moving images with known
// misalignments, documented in RegistrationITKv4/ImageRegistration{1,5}.cxx).
//
// ITK's transform maps a fixed-image point p to the moving image:
// T(p) = R (p - c) + c + t, with c the image centre (origin + size / 2 in
// physical units, unit spacing: (110.5, 128.5) in pixel-centre coordinates for
// 221 x 257) and R turning +x toward +y, which is clockwise on screen: ITK's
// +10 degrees is our -10.

struct ItkTruth {
  double x, y;
};
ItkTruth itk_map(double px, double py, double angle_itk_deg, double tx, double ty) {
  const double a = angle_itk_deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
  const double cx = 110.5, cy = 128.5;
  return {c * (px - cx) - s * (py - cy) + cx + tx, s * (px - cx) + c * (py - cy) + cy + ty};
}

// The central 100x100 patch of the fixed image, and its centre.
struct BrainModel {
  cv::Mat patch;
  double x, y;
};
BrainModel brain_patch(const cv::Mat& fixed) {
  const cv::Rect box((fixed.cols - 100) / 2, (fixed.rows - 100) / 2, 100, 100);
  return {fixed(box).clone(), box.x + 49.5, box.y + 49.5};
}

// Pure integer shift (13, 17): the patch is found exactly there.
TEST(RealImages, BrainShifted13x17) {
  LOAD_OR_SKIP(fixed, kItk, "BrainProtonDensitySliceBorder20.png");
  LOAD_OR_SKIP(moving, kItk, "BrainProtonDensitySliceShifted13x17y.png");
  const BrainModel b = brain_patch(fixed);
  const NccModel model = NccModel::create(b.patch);
  const Match m = best_match(model, moving, {});
  std::cout << "[ figures  ] Brain shifted: found " << m.x << "," << m.y << " score " << m.score << " (expected "
            << b.x + 13 << "," << b.y + 17 << ")\n";
  EXPECT_NEAR(m.x, b.x + 13, 0.1);
  EXPECT_NEAR(m.y, b.y + 17, 0.1);
  EXPECT_GE(m.score, 95.0);
}

// The same with the rotation search on: the angle comes out 0.
TEST(RealImages, BrainShifted13x17WithRotationSearch) {
  LOAD_OR_SKIP(fixed, kItk, "BrainProtonDensitySliceBorder20.png");
  LOAD_OR_SKIP(moving, kItk, "BrainProtonDensitySliceShifted13x17y.png");
  const BrainModel b = brain_patch(fixed);
  ModelOptions mo;
  mo.angles = kFullCircle;
  SearchOptions so;
  so.angles = kFullCircle;
  const Match m = best_match(NccModel::create(b.patch, {}, mo), moving, so);
  EXPECT_NEAR(m.x, b.x + 13, 0.1);
  EXPECT_NEAR(m.y, b.y + 17, 0.1);
  EXPECT_LE(angle_error(m.angle_deg, 0.0), 0.05);
  EXPECT_GE(m.score, 95.0);
}

// Rotated by ITK's 10 degrees about the image centre: our angle -10 (counter-
// clockwise convention), the patch centre where T puts it.
TEST(RealImages, BrainRotated10AboutTheCentre) {
  LOAD_OR_SKIP(fixed, kItk, "BrainProtonDensitySliceBorder20.png");
  LOAD_OR_SKIP(moving, kItk, "BrainProtonDensitySliceRotated10.png");
  const BrainModel b = brain_patch(fixed);
  ModelOptions mo;
  mo.angles = kFullCircle;
  SearchOptions so;
  so.angles = kFullCircle;
  const Match m = best_match(NccModel::create(b.patch, {}, mo), moving, so);
  const ItkTruth t = itk_map(b.x, b.y, 10.0, 0, 0);
  std::cout << "[ figures  ] Brain rotated 10: found " << m.x << "," << m.y << " angle " << m.angle_deg << " score "
            << m.score << " (expected " << t.x << "," << t.y << " angle -10)\n";
  EXPECT_LE(angle_error(m.angle_deg, -10.0), 0.05);
  EXPECT_LE(std::hypot(m.x - t.x, m.y - t.y), 0.1);
  EXPECT_GE(m.score, 90.0);
}

// Rotated 10 degrees and translated. ITK documents (13, 17) as the intended
// translation, but its own registration finds (13.0002, 16.0007) and notes
// the y "off by about one millimeter": the file holds y = 16. Assert the
// angle and x, and y within 0.25 px of ITK's registration result.
TEST(RealImages, BrainRotated10Shifted13x17) {
  LOAD_OR_SKIP(fixed, kItk, "BrainProtonDensitySliceBorder20.png");
  LOAD_OR_SKIP(moving, kItk, "BrainProtonDensitySliceR10X13Y17.png");
  const BrainModel b = brain_patch(fixed);
  ModelOptions mo;
  mo.angles = kFullCircle;
  SearchOptions so;
  so.angles = kFullCircle;
  const Match m = best_match(NccModel::create(b.patch, {}, mo), moving, so);
  const ItkTruth itk = itk_map(b.x, b.y, 0.174582 * 180.0 / kPi, 13.0002, 16.0007);
  std::cout << "[ figures  ] Brain R10X13Y17: found " << m.x << "," << m.y << " angle " << m.angle_deg << " score "
            << m.score << " (ITK's registration " << itk.x << "," << itk.y << " angle " << -0.174582 * 180.0 / kPi
            << ")\n";
  EXPECT_NEAR(std::abs(m.angle_deg), 10.0, 0.1);
  EXPECT_LE(angle_error(m.angle_deg, -10.0), 0.05);  // clockwise on screen
  EXPECT_LE(std::hypot(m.x - itk.x, m.y - itk.y), 0.25);
  EXPECT_GE(m.score, 90.0);
}

// ---------------------------------------------------------------------------
// scikit-image's sample photographs: templates cut out, the image moved.

struct Photo {
  const char* name;
  cv::Rect box;  // the template
  int dx, dy;    // integer shift
  double angle;  // rotation about the image centre, degrees counter-clockwise
};
const Photo kPhotos[] = {
    {"camera.png", cv::Rect(180, 70, 112, 100), 23, -17, 23.5},
    {"coins.png", cv::Rect(170, 90, 72, 72), -31, 12, -61.0},
    {"moon.png", cv::Rect(270, 70, 120, 100), 9, 41, 147.2},
    {"text.png", cv::Rect(150, 40, 140, 80), -19, 5, -12.3},
};

// An integer shift is an exact copy: score 100, the exact position.
TEST(RealImages, PhotosIntegerShift) {
  int ran = 0;
  for (const Photo& p : kPhotos) {
    const cv::Mat img = read_or_empty(kSkimage, p.name);
    if (img.empty()) continue;
    ++ran;
    SCOPED_TRACE(p.name);
    cv::Mat moved(img.size(), CV_8UC1, cv::Scalar(0));
    const cv::Rect src = cv::Rect(-p.dx, -p.dy, img.cols, img.rows) & cv::Rect(0, 0, img.cols, img.rows);
    img(src).copyTo(moved(src + cv::Point(p.dx, p.dy)));
    const double ex = p.box.x + (p.box.width - 1) / 2.0 + p.dx, ey = p.box.y + (p.box.height - 1) / 2.0 + p.dy;
    for (bool rotation : {false, true}) {
      ModelOptions mo;
      SearchOptions so;
      if (rotation) mo.angles = so.angles = kFullCircle;
      const Match m = best_match(NccModel::create(img(p.box).clone(), {}, mo), moved, so);
      EXPECT_NEAR(m.x, ex, 0.01) << (rotation ? "rotation on" : "");
      EXPECT_NEAR(m.y, ey, 0.01) << (rotation ? "rotation on" : "");
      EXPECT_NEAR(m.score, 100.0, 1e-4) << (rotation ? "rotation on" : "");
      EXPECT_LE(angle_error(m.angle_deg, 0.0), 0.01);
    }
  }
  if (ran == 0) GTEST_SKIP() << (testdata_root() / kSkimage).string() << " is absent: run `make testdata`";
}

// Rotated about the image centre (warpAffine, bilinear): the pose where the
// warp puts the template. Real images are not band-limited, so bilinear
// resampling blurs them; the tolerances are those of a real-image check.
TEST(RealImages, PhotosRotated) {
  int ran = 0;
  double worst_pos = 0, worst_ang = 0;
  for (const Photo& p : kPhotos) {
    const cv::Mat img = read_or_empty(kSkimage, p.name);
    if (img.empty()) continue;
    ++ran;
    SCOPED_TRACE(p.name);
    const cv::Point2f c(float((img.cols - 1) / 2.0), float((img.rows - 1) / 2.0));
    const cv::Mat rot = cv::getRotationMatrix2D(c, p.angle, 1.0);
    cv::Mat turned;
    cv::warpAffine(img, turned, rot, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    const double px = p.box.x + (p.box.width - 1) / 2.0, py = p.box.y + (p.box.height - 1) / 2.0;
    const double ex = rot.at<double>(0, 0) * px + rot.at<double>(0, 1) * py + rot.at<double>(0, 2);
    const double ey = rot.at<double>(1, 0) * px + rot.at<double>(1, 1) * py + rot.at<double>(1, 2);
    ModelOptions mo;
    mo.angles = kFullCircle;
    SearchOptions so;
    so.angles = kFullCircle;
    const Match m = best_match(NccModel::create(img(p.box).clone(), {}, mo), turned, so);
    const double pe = std::hypot(m.x - ex, m.y - ey), ae = angle_error(m.angle_deg, p.angle);
    worst_pos = std::max(worst_pos, pe), worst_ang = std::max(worst_ang, ae);
    std::cout << "[ figures  ] " << p.name << " rotated " << p.angle << ": position error " << pe << " px, angle error "
              << ae << " deg, score " << m.score << "\n";
    EXPECT_LE(pe, 0.2) << "found " << m.x << "," << m.y << " expected " << ex << "," << ey;
    EXPECT_LE(ae, 0.1) << "found " << m.angle_deg << " expected " << p.angle;
    EXPECT_GE(m.score, 80.0);
  }
  if (ran == 0) GTEST_SKIP() << (testdata_root() / kSkimage).string() << " is absent: run `make testdata`";
  RecordProperty("photos_rotated_worst_px", std::to_string(worst_pos));
  RecordProperty("photos_rotated_worst_deg", std::to_string(worst_ang));
}

// Several coins at once: each template found where it was cut, as the best
// of its own search, in the unmodified image.
TEST(RealImages, CoinsEachFoundAtItsPlace) {
  LOAD_OR_SKIP(coins, kSkimage, "coins.png");
  for (const cv::Rect box :
       {cv::Rect(20, 20, 64, 64), cv::Rect(300, 10, 70, 70), cv::Rect(25, 215, 70, 70), cv::Rect(300, 135, 70, 70)}) {
    SCOPED_TRACE(::testing::Message() << box);
    const Match m = best_match(NccModel::create(coins(box).clone()), coins, {});
    EXPECT_NEAR(m.x, box.x + (box.width - 1) / 2.0, 0.01);
    EXPECT_NEAR(m.y, box.y + (box.height - 1) / 2.0, 0.01);
    EXPECT_NEAR(m.score, 100.0, 1e-4);
  }
}

}  // namespace
}  // namespace multiscope::match
