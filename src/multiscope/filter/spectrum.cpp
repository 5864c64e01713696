#include "multiscope/filter/spectrum.h"

#include <cmath>
#include <complex>
#include <vector>

namespace multiscope::filter {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;

// DFT of one real line (n <= a few thousand; called twice per image).
std::vector<std::complex<double>> line_dft(const std::vector<float>& x, int keep) {
  cv::Mat in(1, int(x.size()), CV_32F, const_cast<float*>(x.data())), out;
  cv::dft(in, out, cv::DFT_COMPLEX_OUTPUT);
  std::vector<std::complex<double>> f(keep);
  for (int k = 0; k < keep; ++k) {
    const cv::Vec2f z = out.at<cv::Vec2f>(0, k);
    f[k] = {z[0], z[1]};
  }
  return f;
}
}  // namespace

// Moisan's boundary image v has v(0, y) = u(W-1, y) - u(0, y) = -v(W-1, y)
// and the same across the top and bottom rows; its DFT is separable:
// V(k, l) = A(l) (1 - e^{2 pi i k / W}) + B(k) (1 - e^{2 pi i l / H}), A and B
// the 1-D DFTs of those differences, and S = V / (2 cos(2 pi k/W) + 2 cos(2
// pi l/H) - 4), S(0, 0) = 0.
void smooth_component_half(const cv::Mat& image32f, cv::Mat& s_half) {
  CV_Assert(image32f.type() == CV_32F && image32f.rows >= 2 && image32f.cols >= 2);
  const int w = image32f.cols, h = image32f.rows, hw = w / 2 + 1;
  std::vector<float> dcol(h), drow(w);
  for (int y = 0; y < h; ++y) dcol[y] = image32f.at<float>(y, w - 1) - image32f.at<float>(y, 0);
  const float* top = image32f.ptr<float>(0);
  const float* bottom = image32f.ptr<float>(h - 1);
  for (int x = 0; x < w; ++x) drow[x] = bottom[x] - top[x];
  const auto a = line_dft(dcol, h);   // over l
  const auto b = line_dft(drow, hw);  // over k
  std::vector<std::complex<double>> ek(hw), el(h);
  std::vector<double> ck(hw), cl(h);
  for (int k = 0; k < hw; ++k) {
    ek[k] = 1.0 - std::polar(1.0, kTwoPi * k / w);
    ck[k] = 2.0 * std::cos(kTwoPi * k / w);
  }
  for (int l = 0; l < h; ++l) {
    el[l] = 1.0 - std::polar(1.0, kTwoPi * l / h);
    cl[l] = 2.0 * std::cos(kTwoPi * l / h) - 4.0;
  }
  s_half.create(h, hw, CV_32FC2);
  for (int l = 0; l < h; ++l) {
    cv::Vec2f* o = s_half.ptr<cv::Vec2f>(l);
    const std::complex<double> al = a[l], bl = el[l];
    for (int k = 0; k < hw; ++k) {
      const double den = ck[k] + cl[l];
      if (den == 0.0) {
        o[k] = {0.f, 0.f};  // DC: the smooth part carries no mean
        continue;
      }
      const std::complex<double> s = (al * ek[k] + b[k] * bl) / den;
      o[k] = {float(s.real()), float(s.imag())};
    }
  }
}

cv::Mat centred_log_magnitude(const cv::Mat& half, cv::Size size) {
  const int w = size.width, h = size.height;
  CV_Assert(half.type() == CV_32FC2 && half.rows == h && half.cols == w / 2 + 1);
  cv::Mat logmag(size, CV_32F);
  for (int y = 0; y < h; ++y) {
    float* o = logmag.ptr<float>(y);
    const int v = y - h / 2;
    for (int x = 0; x < w; ++x) {
      int u = x - w / 2, vv = v;
      if (u < 0) u = -u, vv = -vv;  // conjugate half
      const int row = ((vv % h) + h) % h;
      const cv::Vec2f z = half.at<cv::Vec2f>(row, u);
      o[x] = std::log1p(std::hypot(z[0], z[1]));
    }
  }
  cv::Mat not_dc(size, CV_8U, cv::Scalar(255));
  not_dc.at<uchar>(h / 2, w / 2) = 0;  // DC would squash the rest; it saturates
  double lo, hi;
  cv::minMaxLoc(logmag, &lo, &hi, nullptr, nullptr, not_dc);
  cv::Mat out;
  logmag.convertTo(out, CV_8U, hi > lo ? 255.0 / (hi - lo) : 0.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
  return out;
}

}  // namespace multiscope::filter
