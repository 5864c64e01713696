#pragma once
// Shared fixtures of the filter tests: synthetic gratings, their measured
// amplitude, and where the real test images are.
#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

namespace multiscope::filter::testing {

constexpr double kPi = 3.14159265358979323846;

// A sinusoidal grating: amplitude in grey levels, period in pixels, the wave
// vector's angle counter-clockwise on screen.
struct Grating {
  double amplitude, period_px, angle_deg, phase;
  double fx() const { return std::cos(angle_deg * kPi / 180) / period_px; }   // cycles per px
  double fy() const { return -std::sin(angle_deg * kPi / 180) / period_px; }  // y down
};

// clean + the gratings (+ Gaussian noise of sigma), rounded to 8 bits.
inline cv::Mat add_gratings(const cv::Mat& clean, const std::vector<Grating>& gs, double noise_sigma = 0,
                            uint64_t seed = 1) {
  cv::Mat f;
  clean.convertTo(f, CV_32F);
  for (const Grating& g : gs)
    for (int y = 0; y < f.rows; ++y)
      for (int x = 0; x < f.cols; ++x)
        f.at<float>(y, x) += float(g.amplitude * std::sin(2 * kPi * (g.fx() * x + g.fy() * y) + g.phase));
  if (noise_sigma > 0) {
    cv::Mat n(f.size(), CV_32F);
    cv::RNG rng(seed);
    rng.fill(n, cv::RNG::NORMAL, 0, noise_sigma);
    f += n;
  }
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

// Complex amplitude of the component of `diff` (CV_32F) at (fx, fy) cycles
// per px, by a direct sum: |a| is the amplitude of a grating at exactly that
// frequency. Independent of the library's transforms.
inline std::complex<double> amplitude_at(const cv::Mat& diff, double fx, double fy) {
  std::complex<double> s = 0;
  std::vector<std::complex<double>> ex(diff.cols);
  for (int x = 0; x < diff.cols; ++x) ex[x] = std::polar(1.0, -2 * kPi * fx * x);
  for (int y = 0; y < diff.rows; ++y) {
    std::complex<double> row = 0;
    const float* d = diff.ptr<float>(y);
    for (int x = 0; x < diff.cols; ++x) row += double(d[x]) * ex[x];
    s += row * std::polar(1.0, -2 * kPi * fy * y);
  }
  return s * 2.0 / double(diff.total());
}

// The same with a Hann taper, for images whose content leaks (real ones):
// the amplitude of the component near (fx, fy).
inline double hann_amplitude_at(const cv::Mat& img8, double fx, double fy) {
  cv::Mat f;
  img8.convertTo(f, CV_32F);
  f -= cv::mean(f)[0];
  double wsum = 0;
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) {
      const double w =
          (0.5 - 0.5 * std::cos(2 * kPi * (x + 0.5) / f.cols)) * (0.5 - 0.5 * std::cos(2 * kPi * (y + 0.5) / f.rows));
      f.at<float>(y, x) *= float(w);
      wsum += w;
    }
  return std::abs(amplitude_at(f, fx, fy)) * double(f.total()) / wsum;
}

inline cv::Mat to_float(const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F);
  return f;
}

}  // namespace multiscope::filter::testing
