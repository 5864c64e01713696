// notch:auto on synthetic periodic noise with a known answer: a clean
// texture plus sinusoidal gratings of amplitude 20 at arbitrary orientations
// and periods that divide neither image side.
#include "multiscope/filter/notch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/filter/peak_spread.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/image/synthetic.h"
#include "test_util.h"

namespace multiscope::filter {
namespace {

using testing::Grating;

struct Case {
  const char* name;
  uint64_t seed;
  std::vector<Grating> gratings;
};

// Clean range 50..205 keeps clean + up to three gratings inside 0..255.
const Case kCases[] = {
    {"two", 7, {{20, 7.3, 23, 0.4}, {20, 11.7, 118, 1.3}}},
    {"three", 8, {{20, 5.1, 71, 2.2}, {20, 9.35, 151, 0.1}, {20, 23.3, 5, 2.9}}},
    {"two_near_axes", 9, {{20, 6.66, 90.5, 1.0}, {20, 16.2, 0.7, 0.3}}},
};

TEST(Notch, AutoRemovesGratings) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const cv::Mat clean = image::random_texture({640, 480}, c.seed, 2.0, 50, 205);
    const cv::Mat noisy = testing::add_gratings(clean, c.gratings);
    NotchFilter f;
    std::vector<SpectralPeak> peaks;
    const cv::Mat out = f.apply(noisy, &peaks);
    const double before = cv::PSNR(noisy, clean), after = cv::PSNR(out, clean);
    std::cout << "[ figures  ] notch:auto " << c.name << ": PSNR " << before << " -> " << after << " dB (+"
              << after - before << "), " << peaks.size() << " peaks\n";
    EXPECT_GE(after - before, 15.0);
    // The gratings are the strongest peaks; weaker ones may follow (their
    // products with the 8-bit rounding are periodic too, 20+ dB down).
    ASSERT_GE(peaks.size(), c.gratings.size());
    for (size_t i = c.gratings.size(); i < peaks.size(); ++i)
      EXPECT_LT(peaks[i].strength_db, peaks[c.gratings.size() - 1].strength_db - 10.0);
    const cv::Mat n_before = testing::to_float(noisy) - testing::to_float(clean);
    const cv::Mat n_after = testing::to_float(out) - testing::to_float(clean);
    for (const Grating& g : c.gratings) {
      const double a0 = std::abs(testing::amplitude_at(n_before, g.fx(), g.fy()));
      const double a1 = std::abs(testing::amplitude_at(n_after, g.fx(), g.fy()));
      const double removed = 1.0 - (a1 * a1) / (a0 * a0);
      std::cout << "[ figures  ]   period " << g.period_px << " px at " << g.angle_deg << " deg: amplitude " << a0
                << " -> " << a1 << ", energy removed " << 100 * removed << " %\n";
      EXPECT_NEAR(a0, 20.0, 0.5);
      EXPECT_GE(removed, 0.95);
      // Found where it is: some peak within 0.5 bin of the grating (or its conjugate).
      double best = 1e9;
      for (size_t i = 0; i < c.gratings.size(); ++i) {
        const SpectralPeak& p = peaks[i];
        for (double s : {1.0, -1.0})
          best = std::min(best, std::hypot(p.u_bins - s * g.fx() * 640, p.v_bins - s * g.fy() * 480));
      }
      EXPECT_LE(best, 0.5);
    }
  }
}

// A noise-free image is left (nearly) untouched.
TEST(Notch, AutoLeavesCleanImagesAlone) {
  for (uint64_t seed : {7u, 8u, 9u, 21u}) {
    for (double sigma : {1.0, 2.0, 4.0}) {
      const cv::Mat clean = image::random_texture({640, 480}, seed, sigma);
      NotchFilter f;
      std::vector<SpectralPeak> peaks;
      const cv::Mat out = f.apply(clean, &peaks);
      EXPECT_GE(cv::PSNR(out, clean), 40.0)
          << "seed " << seed << " sigma " << sigma << ", " << peaks.size() << " peaks";
    }
  }
  // Sensor noise alone is not periodic either.
  const cv::Mat clean = image::random_texture({640, 480}, 5, 2.0, 50, 205);
  const cv::Mat noisy = testing::add_gratings(clean, {}, 4.0, 3);
  NotchFilter f;
  std::vector<SpectralPeak> peaks;
  const cv::Mat out = f.apply(noisy, &peaks);
  EXPECT_TRUE(peaks.empty()) << peaks.size() << " peaks in white noise";
  EXPECT_GE(cv::PSNR(out, noisy), 40.0);
}

// With sensor noise on top the gratings are still found and removed: what is
// left is the sensor noise, plus the clean texture that lay under the
// notches (this texture has much of its power near the gratings' periods;
// measured: 1.3 grey levels^2 of the 17.3 left in the interior).
TEST(Notch, AutoWithSensorNoise) {
  const cv::Mat clean = image::random_texture({640, 480}, 12, 2.0, 50, 205);
  const std::vector<Grating> gs{{20, 8.1, 33, 0.2}, {20, 13.9, 101, 1.7}};
  const cv::Mat noisy = testing::add_gratings(clean, gs, 4.0, 5);
  const cv::Mat sensor_only = testing::add_gratings(clean, {}, 4.0, 5);
  NotchFilter f;
  const cv::Mat out = f.apply(noisy);
  EXPECT_GE(cv::PSNR(out, clean), cv::PSNR(sensor_only, clean) - 1.0);
  EXPECT_GE(cv::PSNR(out, clean) - cv::PSNR(noisy, clean), 10.0);
}

// Listed frequencies remove the same gratings; so does a mask painted on the
// spectrum, as in the paper.
TEST(Notch, ListedAndMaskModes) {
  const cv::Mat clean = image::random_texture({640, 480}, 7, 2.0, 50, 205);
  const std::vector<Grating> gs{{20, 7.3, 23, 0.4}, {20, 11.7, 118, 1.3}};
  const cv::Mat noisy = testing::add_gratings(clean, gs);
  NotchOptions listed;
  listed.mode = NotchMode::listed;
  for (const Grating& g : gs) listed.at_bins.emplace_back(-g.fx() * 640, -g.fy() * 480);  // either conjugate
  NotchFilter fl(listed);
  std::vector<SpectralPeak> peaks;
  const cv::Mat out_l = fl.apply(noisy, &peaks);
  ASSERT_EQ(peaks.size(), 2u);
  EXPECT_GE(peaks[0].u_bins, 0.0);
  EXPECT_GE(cv::PSNR(out_l, clean) - cv::PSNR(noisy, clean), 15.0);

  // The mask: 0 in discs of radius 6 bins round one of each pair (the
  // conjugate follows), soft-edged to limit ringing.
  cv::Mat mask(480, 640, CV_8U, cv::Scalar(255));
  for (const Grating& g : gs)
    cv::circle(mask, cv::Point(int(std::lround(320 + g.fx() * 640)), int(std::lround(240 + g.fy() * 480))), 6,
               cv::Scalar(0), cv::FILLED);
  cv::GaussianBlur(mask, mask, {}, 1.5);
  NotchOptions mo;
  mo.mode = NotchMode::mask;
  mo.mask = mask;
  NotchFilter fm(mo);
  const cv::Mat out_m = fm.apply(noisy);
  const double gain = cv::PSNR(out_m, clean) - cv::PSNR(noisy, clean);
  std::cout << "[ figures  ] notch:mask gain " << gain << " dB, notch:at gain "
            << cv::PSNR(out_l, clean) - cv::PSNR(noisy, clean) << " dB\n";
  EXPECT_GE(gain, 8.0);  // circular: worse near the borders, as docs/filter.md explains
  for (const Grating& g : gs) {
    const double a =
        std::abs(testing::amplitude_at(testing::to_float(out_m) - testing::to_float(clean), g.fx(), g.fy()));
    EXPECT_LE(a * a, 0.05 * 400.0);
  }
  mo.mask = cv::Mat(100, 100, CV_8U, cv::Scalar(255));
  NotchFilter bad(mo);
  EXPECT_THROW(bad.apply(noisy), InputError);
}

// The two FFT backends find the same grating and filter alike (each pads to
// its own fast size, so the outputs differ a little near the borders).
TEST(Notch, BackendsAgree) {
  const cv::Mat clean = image::random_texture({320, 240}, 4, 2.0, 50, 205);
  const cv::Mat noisy = testing::add_gratings(clean, {{20, 6.1, 40, 0.3}});
  NotchFilter a({}, FftBackend::fftw), b({}, FftBackend::opencv);
  std::vector<SpectralPeak> pa, pb;
  const cv::Mat oa = a.apply(noisy, &pa), ob = b.apply(noisy, &pb);
  // The grating first in both (weak products of rounding near the threshold
  // may come and go with the padding).
  ASSERT_FALSE(pa.empty());
  ASSERT_FALSE(pb.empty());
  EXPECT_LE(std::hypot(pa[0].u_bins - pb[0].u_bins, pa[0].v_bins - pb[0].v_bins), 0.25);
  EXPECT_GE(cv::PSNR(oa, clean) - cv::PSNR(noisy, clean), 15.0);
  EXPECT_GE(cv::PSNR(ob, clean) - cv::PSNR(noisy, clean), 15.0);
  EXPECT_GE(cv::PSNR(oa, ob), 40.0);
}

TEST(Notch, OddSizesWork) {
  const cv::Mat clean = image::random_texture({331, 257}, 2, 2.0, 50, 205);
  const cv::Mat noisy = testing::add_gratings(clean, {{20, 6.3, 60, 0.0}});
  for (auto backend : {FftBackend::fftw, FftBackend::opencv}) {
    NotchFilter f({}, backend);
    const cv::Mat out = f.apply(noisy);
    EXPECT_GE(cv::PSNR(out, clean) - cv::PSNR(noisy, clean), 15.0) << backend_name(backend);
  }
}

// An object's own periodic detail (sharp stripes in a 160x120 patch: an IC's
// leads in focus) makes peaks as strong as a grating's, but only where the
// object is: the grating over the whole frame is notched, the patch is not.
TEST(Notch, AutoLeavesPeriodicDetailOfOnePatchAlone) {
  const cv::Mat clean = image::random_texture({640, 480}, 3, 2.0, 50, 205);
  cv::Mat object = clean.clone();
  const cv::Rect patch(240, 180, 160, 120);
  for (int y = patch.y; y < patch.br().y; ++y)
    for (int x = patch.x; x < patch.br().x; ++x) object.at<uchar>(y, x) = (x / 4) % 2 ? 215 : 40;  // period 8 px
  const Grating g{20, 9.35, 151, 0.1};
  const cv::Mat noisy = testing::add_gratings(object, {g});
  auto patch_rms = [&](const cv::Mat& out) {
    cv::Mat d;
    cv::absdiff(out(patch), object(patch), d);
    d.convertTo(d, CV_32F);
    return std::sqrt(cv::mean(d.mul(d))[0]);
  };
  NotchOptions all, spread;
  all.min_spread = 0;
  spread.min_spread = 0.6;  // as the realistic rig's views set it
  std::vector<SpectralPeak> peaks_all, peaks;
  const double rms_all = patch_rms(NotchFilter(all).apply(noisy, &peaks_all));
  const double rms = patch_rms(NotchFilter(spread).apply(noisy, &peaks));
  std::cout << "[ figures  ] notch:auto on a striped patch: " << peaks_all.size() << " peaks, patch rms error "
            << rms_all << "; peaks spread over the frame only: " << peaks.size() << ", " << rms << "\n";
  // The stripes' odd harmonics, (80 k, 0) bins: found, but left alone.
  auto near_stripes = [](const SpectralPeak& p) { return std::abs(p.v_bins) < 2 && std::abs(p.u_bins) > 40; };
  EXPECT_TRUE(std::any_of(peaks_all.begin(), peaks_all.end(), near_stripes));
  EXPECT_FALSE(std::any_of(peaks.begin(), peaks.end(), near_stripes));
  // The grating (the strongest peak) is notched.
  ASSERT_FALSE(peaks.empty());
  double off = 1e9;  // from the grating or its conjugate, in bins
  for (double s : {1.0, -1.0})
    off = std::min(off, std::hypot(peaks[0].u_bins - s * g.fx() * 640, peaks[0].v_bins - s * g.fy() * 480));
  EXPECT_LE(off, 0.5);
  EXPECT_GE(peak_spread(noisy, peaks[0]), 0.8);
  EXPECT_LE(rms, 3.0);
  EXPECT_GE(rms_all, 2 * rms);
}

TEST(Notch, BadInput) {
  NotchFilter f;
  EXPECT_THROW(f.apply(cv::Mat()), InputError);
  EXPECT_THROW(f.apply(cv::Mat(8, 8, CV_8U, cv::Scalar(1))), InputError);
  EXPECT_THROW(f.apply(cv::Mat(64, 64, CV_32F, cv::Scalar(1))), InputError);
  NotchOptions o;
  o.width_bins = 0;
  EXPECT_THROW(NotchFilter{o}, InputError);
}

}  // namespace
}  // namespace multiscope::filter
