#include "multiscope/filter/fft.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "multiscope/filter/spectrum.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::filter {
namespace {

// Both backends give cv::dft's full complex spectrum, in the half layout.
TEST(Fft, BackendsMatchTheFullComplexDft) {
  for (const cv::Size size : {cv::Size(64, 48), cv::Size(33, 20), cv::Size(40, 27), cv::Size(17, 19)}) {
    cv::Mat img(size, CV_32F);
    cv::randu(img, -100, 100);
    cv::Mat full;
    cv::dft(img, full, cv::DFT_COMPLEX_OUTPUT);
    for (auto backend : {FftBackend::fftw, FftBackend::opencv}) {
      SCOPED_TRACE(::testing::Message() << size << " " << backend_name(backend));
      RealFft2d fft(size, backend);
      img.copyTo(fft.real());
      fft.forward();
      ASSERT_EQ(fft.half().cols, size.width / 2 + 1);
      double worst = 0;
      for (int v = 0; v < size.height; ++v)
        for (int u = 0; u <= size.width / 2; ++u) {
          const cv::Vec2f a = fft.half().at<cv::Vec2f>(v, u), b = full.at<cv::Vec2f>(v, u);
          worst = std::max(worst, double(std::hypot(a[0] - b[0], a[1] - b[1])));
        }
      EXPECT_LE(worst, 1e-2);
      fft.inverse();
      cv::Mat back = fft.real() / double(size.area());
      double err = 0;
      cv::minMaxLoc(cv::abs(back - img), nullptr, &err);
      EXPECT_LE(err, 1e-3);
    }
  }
}

// The smooth component's closed form equals the DFT of Moisan's boundary
// image divided by the Laplacian's symbol, and taking it away leaves no jump
// where the right edge meets the left.
TEST(Spectrum, PeriodicPlusSmooth) {
  const int w = 64, h = 48;
  cv::Mat u(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) u.at<float>(y, x) = float(20 * std::sin(0.81 * x + 0.45 * y) + 0.5 * x + 0.2 * y);
  cv::Mat s;
  smooth_component_half(u, s);
  cv::Mat v = cv::Mat::zeros(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    const float d = u.at<float>(y, w - 1) - u.at<float>(y, 0);
    v.at<float>(y, 0) += d, v.at<float>(y, w - 1) -= d;
  }
  for (int x = 0; x < w; ++x) {
    const float d = u.at<float>(h - 1, x) - u.at<float>(0, x);
    v.at<float>(0, x) += d, v.at<float>(h - 1, x) -= d;
  }
  cv::Mat vf;
  cv::dft(v, vf, cv::DFT_COMPLEX_OUTPUT);
  double worst = 0;
  for (int l = 0; l < h; ++l)
    for (int k = 0; k <= w / 2; ++k) {
      const double den = 2 * std::cos(2 * CV_PI * k / w) + 2 * std::cos(2 * CV_PI * l / h) - 4;
      if (den == 0) continue;
      const cv::Vec2f a = vf.at<cv::Vec2f>(l, k), b = s.at<cv::Vec2f>(l, k);
      worst = std::max(worst, std::hypot(a[0] / den - b[0], a[1] / den - b[1]));
    }
  EXPECT_LE(worst, 0.05);
  RealFft2d fft({w, h}, FftBackend::opencv);
  s.copyTo(fft.half());
  fft.inverse();
  const cv::Mat p = u - fft.real() / double(w * h);
  double jump_u = 0, jump_p = 0;
  for (int y = 0; y < h; ++y) {
    jump_u += std::abs(u.at<float>(y, w - 1) - u.at<float>(y, 0));
    jump_p += std::abs(p.at<float>(y, w - 1) - p.at<float>(y, 0));
  }
  EXPECT_LT(jump_p, 0.25 * jump_u);
}

// The column-subset transform gives the full transform's columns, and back
// the full inverse of a spectrum that is zero on the other columns.
TEST(Fft, ColumnSubsetMatchesTheFullTransform) {
  for (const cv::Size size : {cv::Size(672, 504), cv::Size(33, 20), cv::Size(40, 27)}) {
    SCOPED_TRACE(::testing::Message() << size);
    const int rows = size.height - 5;  // the rest: zero padding
    cv::Mat img(size, CV_32F, cv::Scalar(0));
    cv::randu(img.rowRange(0, rows), -100, 100);
    const std::vector<int> us{size.width / 2, 0, 3, 4, 9};
    RealFft2d full(size, FftBackend::fftw);
    ColumnSubsetFft sub(size);
    sub.set_columns(us);
    img.copyTo(full.real());
    img.copyTo(sub.real());
    sub.real().rowRange(rows, size.height).setTo(12345.f);  // ignored: taken as zero
    full.forward();
    sub.forward(rows);
    ASSERT_EQ(sub.spectrum().rows, int(us.size()));
    double worst = 0, scale = 0;
    for (size_t j = 0; j < us.size(); ++j)
      for (int v = 0; v < size.height; ++v) {
        const cv::Vec2f a = sub.spectrum().at<cv::Vec2f>(int(j), v), b = full.half().at<cv::Vec2f>(v, us[j]);
        worst = std::max(worst, double(std::hypot(a[0] - b[0], a[1] - b[1])));
        scale = std::max(scale, double(std::hypot(b[0], b[1])));
      }
    EXPECT_LE(worst, 1e-5 * scale);
    // Back: zero every other column of the full spectrum.
    cv::Mat kept(full.half().size(), CV_32FC2, cv::Scalar::all(0));
    for (int u : us) full.half().col(u).copyTo(kept.col(u));
    kept.copyTo(full.half());
    full.inverse();
    sub.inverse(rows);
    double err = 0, ref = 0;
    cv::minMaxLoc(cv::abs(sub.real().rowRange(0, rows) - full.real().rowRange(0, rows)), nullptr, &err);
    cv::minMaxLoc(cv::abs(full.real()), nullptr, &ref);
    EXPECT_LE(err, 1e-5 * ref);
    EXPECT_GT(ref, 0.0);
  }
  ColumnSubsetFft sub({16, 16});
  EXPECT_THROW(sub.set_columns({9}), std::out_of_range);
}

TEST(Spectrum, DisplayIsCentred) {
  cv::Mat img(64, 64, CV_32F);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) img.at<float>(y, x) = float(128 + 50 * std::cos(2 * CV_PI * 8 * x / 64.0));
  RealFft2d fft({64, 64}, FftBackend::fftw);
  img.copyTo(fft.real());
  fft.forward();
  const cv::Mat d = centred_log_magnitude(fft.half(), {64, 64});
  // u = +-8 cycles per width: pixels (32 +- 8, 32), the brightest apart from DC.
  EXPECT_EQ(d.at<uchar>(32, 40), 255);
  EXPECT_EQ(d.at<uchar>(32, 24), 255);
}

}  // namespace
}  // namespace multiscope::filter
