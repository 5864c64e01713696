#include "multiscope/match/pose_refiner.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace multiscope::match {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

PoseRefiner::PoseRefiner(const cv::Mat& values32f, const cv::Mat& mask8, double cx, double cy, int max_points) {
  CV_Assert(values32f.type() == CV_32FC1 && mask8.type() == CV_8UC1);
  struct Cand {
    int x, y;
    float gx, gy, g2;
  };
  std::vector<Cand> cands;
  const int w = values32f.cols, h = values32f.rows;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      bool ok = true;
      for (int j = -1; j <= 1 && ok; ++j)
        for (int i = -1; i <= 1 && ok; ++i) ok = mask8.at<uchar>(y + j, x + i) != 0;
      if (!ok) continue;
      // Central differences: the derivative of the same linear interpolant the
      // image side samples.
      const float gx = 0.5f * (values32f.at<float>(y, x + 1) - values32f.at<float>(y, x - 1));
      const float gy = 0.5f * (values32f.at<float>(y + 1, x) - values32f.at<float>(y - 1, x));
      cands.push_back({x, y, gx, gy, gx * gx + gy * gy});
    }
  if (int(cands.size()) > max_points) {
    std::nth_element(cands.begin(), cands.begin() + max_points, cands.end(),
                     [](const Cand& a, const Cand& b) { return a.g2 > b.g2; });
    cands.resize(max_points);
  }
  cv::Matx33d h3 = cv::Matx33d::zeros();
  double tsum = 0;
  for (const Cand& c : cands) {
    const double dx = c.x - cx, dy = c.y - cy;
    // d W / d theta at theta = 0 for W = R(theta) d: (dy, -dx).
    const double jt = c.gx * dy - c.gy * dx;
    const double j[3] = {c.gx, c.gy, jt};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) h3(a, b) += j[a] * j[b];
    dx_.push_back(float(dx));
    dy_.push_back(float(dy));
    t_.push_back(values32f.at<float>(c.y, c.x));
    jx_.push_back(c.gx);
    jy_.push_back(c.gy);
    jt_.push_back(float(jt));
    tsum += values32f.at<float>(c.y, c.x);
  }
  t_mean_ = cands.empty() ? 0 : tsum / double(cands.size());
  cv::Matx22d h2(h3(0, 0), h3(0, 1), h3(1, 0), h3(1, 1));
  h2_inv_ = std::abs(cv::determinant(h2)) > 1e-12 ? h2.inv() : cv::Matx22d::zeros();
  h3_inv_ = std::abs(cv::determinant(h3)) > 1e-12 ? h3.inv() : cv::Matx33d::zeros();
}

std::optional<Pose> PoseRefiner::refine(const cv::Mat& img8, const Pose& start, bool with_angle,
                                        double max_shift_px, double max_turn_deg) const {
  const std::size_t n = dx_.size();
  if (n < 8) return std::nullopt;
  if (with_angle ? h3_inv_(0, 0) == 0 : h2_inv_(0, 0) == 0) return std::nullopt;
  double tx = start.x, ty = start.y, th = start.angle_deg * kPi / 180.0;
  const int w = img8.cols, h = img8.rows;
  std::vector<float> iv(n);
  double last_step = 1e9;
  for (int it = 0; it < 20; ++it) {
    const double c = std::cos(th), s = std::sin(th);
    // Sample the image at the warped model pixels (bilinear).
    double si = 0, sii = 0, sti = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double px = tx + c * dx_[k] + s * dy_[k];
      const double py = ty - s * dx_[k] + c * dy_[k];
      const int x0 = int(std::floor(px)), y0 = int(std::floor(py));
      if (x0 < 0 || y0 < 0 || x0 + 1 >= w || y0 + 1 >= h) return std::nullopt;
      const float fx = float(px - x0), fy = float(py - y0);
      const uchar* r0 = img8.ptr<uchar>(y0) + x0;
      const uchar* r1 = r0 + img8.step[0];
      const float top = r0[0] + fx * (float(r0[1]) - float(r0[0]));
      const float bot = r1[0] + fx * (float(r1[1]) - float(r1[0]));
      const float v = top + fy * (bot - top);
      iv[k] = v;
      si += v;
      sii += double(v) * v;
      sti += double(v) * t_[k];
    }
    const double dn = double(n);
    const double mi = si / dn, vi = sii - si * mi;
    if (vi <= 1e-9 * dn) return std::nullopt;
    // Least-squares gain and offset mapping the image samples onto the model.
    const double alpha = (sti - mi * t_mean_ * dn) / vi, beta = t_mean_ - alpha * mi;
    double b0 = 0, b1 = 0, b2 = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double e = alpha * iv[k] + beta - t_[k];
      b0 += jx_[k] * e;
      b1 += jy_[k] * e;
      b2 += jt_[k] * e;
    }
    double ddx, ddy, dth = 0;
    if (with_angle) {
      const cv::Vec3d d = h3_inv_ * cv::Vec3d(b0, b1, b2);
      ddx = d[0], ddy = d[1], dth = d[2];
    } else {
      const cv::Vec2d d = h2_inv_ * cv::Vec2d(b0, b1);
      ddx = d[0], ddy = d[1];
    }
    // W <- W o W(delta)^-1: theta -= dtheta, t -= R(theta) dt.
    th -= dth;
    const double c2 = std::cos(th), s2 = std::sin(th);
    tx -= c2 * ddx + s2 * ddy;
    ty -= -s2 * ddx + c2 * ddy;
    if (std::hypot(tx - start.x, ty - start.y) > max_shift_px ||
        std::abs(th * 180.0 / kPi - start.angle_deg) > max_turn_deg)
      return std::nullopt;
    last_step = std::hypot(ddx, ddy) + std::abs(dth) * 64.0;
    if (last_step < 1e-4) break;
  }
  // Noise can leave a tiny limit cycle; a step that small is converged enough.
  if (last_step > 1e-2) return std::nullopt;
  return Pose{tx, ty, th * 180.0 / kPi};
}

}  // namespace multiscope::match
