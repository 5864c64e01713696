// notch:auto on real periodic noise that nobody here made, unpacked from
// Debian packages by scripts/fetch-test-data.sh (`make testdata`); each test
// skips, saying so, when its image is absent.
#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/imgproc.hpp>

#include "common/testdata.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/image/grey.h"
#include "test_util.h"

namespace multiscope::filter {
namespace {

namespace fs = std::filesystem;
const char* kOpencvDoc = "usr/share/doc/opencv-doc/opencv4/html";
const char* kOpencvData = "usr/share/doc/opencv-doc/examples/data";
const char* kSkimage = "usr/lib/python3/dist-packages/skimage/data";

using ::multiscope::testing::read_testdata_or_empty;
cv::Mat read_or_empty(const char* dir, const char* name) { return read_testdata_or_empty(dir, name); }

struct Outcome {
  std::vector<SpectralPeak> peaks;
  double energy_before = 0, energy_after = 0;  // summed squared amplitude at the peaks
  double lowpass_psnr = 0;                     // image content below the peaks, in against out
};

// Runs a notch step and measures, independently of the filter's own
// transforms, the periodic energy at the peaks it found (a Hann-tapered
// direct sum at each frequency) and how much of the rest of the image
// (Gaussian low-pass of sigma_px) stayed put.
Outcome run_notch(const cv::Mat& img, const std::string& step, double lowpass_sigma_px) {
  Pipeline p = Pipeline::parse(step, FftPlanning::estimate);  // one image per size
  std::vector<StepReport> r;
  const cv::Mat out = p.apply(img, &r);
  Outcome o;
  o.peaks = r.at(0).peaks;
  for (const SpectralPeak& pk : o.peaks) {
    const double fx = pk.u_bins / img.cols, fy = pk.v_bins / img.rows;
    o.energy_before += std::pow(testing::hann_amplitude_at(img, fx, fy), 2);
    o.energy_after += std::pow(testing::hann_amplitude_at(out, fx, fy), 2);
  }
  cv::Mat a, b;
  cv::GaussianBlur(img, a, {}, lowpass_sigma_px);
  cv::GaussianBlur(out, b, {}, lowpass_sigma_px);
  o.lowpass_psnr = cv::PSNR(a, b);
  return o;
}

void print(const char* name, const Outcome& o) {
  std::cout << "[ figures  ] " << name << ": " << o.peaks.size() << " peaks";
  for (size_t i = 0; i < std::min<size_t>(3, o.peaks.size()); ++i)
    std::cout << (i ? ", " : " (strongest: ") << o.peaks[i].period_px << " px at " << o.peaks[i].angle_deg << " deg, "
              << o.peaks[i].strength_db << " dB";
  std::cout << (o.peaks.empty() ? "" : ")");
  // No peaks, no energy at them: say so rather than print 0/0.
  if (o.energy_before > 0)
    std::cout << "; periodic energy removed " << 100.0 * (1.0 - o.energy_after / o.energy_before) << " %";
  else
    std::cout << "; no periodic energy to remove";
  std::cout << "; low-pass PSNR " << o.lowpass_psnr << " dB\n";
}

// OpenCV's halftone example (the photo of its periodic-noise tutorial): a
// screen of about 5.5 px at +-45 degrees and its harmonics.
TEST(RealPeriodicNoise, OpencvHalftone) {
  LOAD_OR_SKIP(img, kOpencvDoc, "period_input.jpg");
  const Outcome o = run_notch(img, "notch:auto", 4.0);
  print("period_input.jpg notch:auto", o);
  ASSERT_GE(o.peaks.size(), 4u);
  // The two strongest are the screen's fundamentals: a period of 4-8 px, the
  // two diagonals.
  for (int i = 0; i < 2; ++i) {
    EXPECT_GE(o.peaks[i].period_px, 4.0);
    EXPECT_LE(o.peaks[i].period_px, 8.0);
  }
  EXPECT_NEAR(std::abs(o.peaks[0].angle_deg - o.peaks[1].angle_deg), 90.0, 10.0);
  EXPECT_LE(o.energy_after, 0.1 * o.energy_before);
  EXPECT_GE(o.lowpass_psnr, 30.0);
  // Wider notches (the screen's peaks are spread by the photo under it) take more.
  const Outcome wide = run_notch(img, "notch:auto,width=10", 4.0);
  print("period_input.jpg notch:auto,width=10", wide);
  EXPECT_LE(wide.energy_after, 0.1 * wide.energy_before);
}

// scikit-image's cell (a quantitative phase image) has faint fringes of about
// 13-15 px; they stand some 9 dB out of the spectrum, under the default
// threshold, which is set for no false peaks on ordinary photographs.
TEST(RealPeriodicNoise, SkimageCellFringes) {
  LOAD_OR_SKIP(img, kSkimage, "cell.png");
  const Outcome dflt = run_notch(img, "notch:auto", 4.0);
  print("cell.png notch:auto", dflt);
  const Outcome o = run_notch(img, "notch:auto,threshold=8", 4.0);
  print("cell.png notch:auto,threshold=8", o);
  ASSERT_GE(o.peaks.size(), 1u);
  bool fringe = false;
  for (const SpectralPeak& p : o.peaks) fringe = fringe || (p.period_px >= 12 && p.period_px <= 16);
  EXPECT_TRUE(fringe) << "no peak with a period of 12-16 px";
  EXPECT_LE(o.energy_after, 0.1 * o.energy_before);
  EXPECT_GE(o.lowpass_psnr, 40.0);
}

// Photographs without periodic noise: the default search finds nothing and
// the image comes back as it was.
TEST(RealPeriodicNoise, PhotosWithoutPeriodicNoiseAreLeftAlone) {
  int ran = 0;
  for (const char* name : {"camera.png", "moon.png", "astronaut.png", "chelsea.png", "coffee.png", "horse.png",
                           "microaneurysms.png", "rocket.jpg", "retina.jpg", "motorcycle_left.png"}) {
    const cv::Mat img = read_or_empty(kSkimage, name);
    if (img.empty()) continue;
    ++ran;
    Pipeline p = Pipeline::parse("notch:auto", FftPlanning::estimate);
    std::vector<StepReport> r;
    const cv::Mat out = p.apply(img, &r);
    EXPECT_TRUE(r[0].peaks.empty()) << name << ": " << r[0].peaks.size() << " peaks, the first "
                                    << r[0].peaks[0].period_px << " px, " << r[0].peaks[0].strength_db << " dB";
    EXPECT_GE(cv::PSNR(out, img), 40.0) << name;
  }
  if (ran == 0)
    GTEST_SKIP() << (::multiscope::testing::testdata_root() / kSkimage).string() << " is absent: run `make testdata`";
}

// Stripes along the rows or the columns (line noise, an analogue grabber's hum
// bars) and gratings a degree or less off the axes, from 3 px periods down to
// 0.06 cycles/px, on real photographs: notch:auto removes them as it removes
// the other angles. The photographs are brought to grey levels 25..229 first
// so that the stripes (amplitude 20) do not clip: a clipped stripe is no
// longer periodic, and its loss would be the clipping's.
TEST(RealPeriodicNoise, AxisAlignedStripesAreRemoved) {
  struct Photo {
    const char *dir, *name;
  };
  const Photo photos[] = {{kSkimage, "camera.png"},          {kSkimage, "coffee.png"},    {kSkimage, "chelsea.png"},
                          {kSkimage, "motorcycle_left.png"}, {kOpencvData, "fruits.jpg"}, {kOpencvData, "baboon.jpg"},
                          {kOpencvData, "starry_night.jpg"}};
  const double angles[] = {0.0, 90.0, 0.5, 1.0, 89.0, 89.5, 179.0};
  const double periods[] = {3.0, 5.0, 9.0, 1.0 / 0.06};
  int ran = 0;
  double worst = 1e9;
  for (const Photo& ph : photos) {
    cv::Mat img = read_or_empty(ph.dir, ph.name);
    if (img.empty()) continue;
    ++ran;
    img.convertTo(img, CV_8U, 0.8, 25);
    {  // no stripes: left alone
      Pipeline p = Pipeline::parse("notch:auto", FftPlanning::estimate);
      EXPECT_GE(cv::PSNR(p.apply(img), img), 40.0) << ph.name;
    }
    double least = 1e9;
    for (double a : angles)
      for (double period : periods) {
        const cv::Mat noisy = testing::add_gratings(img, {{20.0, period, a, 0.7}});
        Pipeline p = Pipeline::parse("notch:auto", FftPlanning::estimate);
        std::vector<StepReport> r;
        const cv::Mat out = p.apply(noisy, &r);
        const double gain = cv::PSNR(out, img) - cv::PSNR(noisy, img);
        least = std::min(least, gain);
        EXPECT_GE(gain, 15.0) << ph.name << ": stripes at " << a << " deg, period " << period << " px, "
                              << r[0].peaks.size() << " peaks";
      }
    std::cout << "[ figures  ] " << ph.name << ": axis-aligned stripes, least PSNR gain " << least << " dB\n";
    worst = std::min(worst, least);
  }
  if (ran == 0) GTEST_SKIP() << "the photographs are absent: run `make testdata`";
  RecordProperty("axis_stripes_least_gain_db", std::to_string(worst));
}

}  // namespace
}  // namespace multiscope::filter
