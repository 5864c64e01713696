#include "multiscope/sim/defocus.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace multiscope::sim {

namespace {
// Up to this sigma the discrete Gaussian, from its series; beyond, sampled.
constexpr double kDiscreteUpToPx = 1.5;

// e^-t I_n(t) by the series of I_n: sum_k (t/2)^(2k+n) / (k! (n+k)!), which
// converges fast for t <= 2.25.
double discrete_gaussian(int n, double t) {
  double term = std::exp(-t);
  for (int i = 1; i <= n; ++i) term *= (t / 2) / i;  // (t/2)^n / n!
  double sum = 0;
  for (int k = 0; k < 60 && term > 1e-17 * (sum + 1e-300); ++k) {
    sum += term;
    term *= (t / 2) * (t / 2) / ((k + 1) * double(n + k + 1));
  }
  return sum;
}
}  // namespace

int defocus_radius_px(double sigma_px) {
  if (!(sigma_px >= kMinDefocusSigmaPx)) return 0;
  // The sampled Gaussian's radius as the compositor always used it; the
  // discrete one's up to the last tap above 1e-4 (a fortieth of a grey level
  // on an edge of 255).
  if (sigma_px > kDiscreteUpToPx) return int(std::ceil(3.0 * sigma_px));
  int r = 1;
  while (discrete_gaussian(r + 1, sigma_px * sigma_px) >= 1e-4) ++r;
  return r;
}

std::vector<float> defocus_kernel(double sigma_px) {
  const int r = std::max(1, defocus_radius_px(sigma_px));
  std::vector<double> w(size_t(2 * r + 1));
  const double t = sigma_px * sigma_px;
  for (int n = -r; n <= r; ++n)
    w[size_t(n + r)] = sigma_px > kDiscreteUpToPx ? std::exp(-n * n / (2 * t)) : discrete_gaussian(std::abs(n), t);
  double sum = 0;
  for (double x : w) sum += x;
  std::vector<float> k;
  for (double x : w) k.push_back(float(x / sum));
  return k;
}

void defocus_blur(cv::Mat& image, double sigma_px, int border) {
  if (!(sigma_px >= kMinDefocusSigmaPx)) return;
  if (sigma_px > kDiscreteUpToPx) {  // exactly as before: the sampled Gaussian
    const int r = defocus_radius_px(sigma_px);
    cv::GaussianBlur(image, image, cv::Size(2 * r + 1, 2 * r + 1), sigma_px, sigma_px, border);
    return;
  }
  const std::vector<float> k = defocus_kernel(sigma_px);
  const cv::Mat kernel(1, int(k.size()), CV_32F, const_cast<float*>(k.data()));
  cv::sepFilter2D(image, image, CV_32F, kernel, kernel, cv::Point(-1, -1), 0, border);
}

}  // namespace multiscope::sim
