#include "multiscope/sim/coverage.h"

#include <algorithm>
#include <cmath>

namespace multiscope::sim {

void CoverageRaster::reset(cv::Rect area) {
  area_ = area;
  acc_.assign(size_t(std::max(area.height, 0)) * size_t(std::max(area.width, 0) + 1), 0.f);
}

void CoverageRaster::add_polygon(const std::vector<cv::Point2d>& px) {
  if (area_.width <= 0 || area_.height <= 0) return;
  // Local coordinates with pixel column c covering [c, c + 1).
  const double ox = area_.x - 0.5, oy = area_.y - 0.5;
  // One orientation for all polygons, so that neighbours add instead of cancel.
  double twice_area = 0;
  for (size_t i = 0, n = px.size(); i < n; ++i) twice_area += px[i].x * px[(i + 1) % n].y - px[(i + 1) % n].x * px[i].y;
  const double sign = twice_area < 0 ? -1.0 : 1.0;
  for (size_t i = 0, n = px.size(); i < n; ++i) {
    const cv::Point2d& a = px[i];
    const cv::Point2d& b = px[(i + 1) % n];
    add_segment(a.x - ox, a.y - oy, b.x - ox, b.y - oy, sign);
  }
}

void CoverageRaster::add_segment(double x0, double y0, double x1, double y1, double dir) {
  if (!(y0 != y1)) return;  // horizontal (or NaN): leaves no area to its right
  if (y0 > y1) std::swap(x0, x1), std::swap(y0, y1), dir = -dir;
  const double h = area_.height;
  const double ya = std::max(y0, 0.0), yb = std::min(y1, h);
  if (ya >= yb) return;
  const double dxdy = (x1 - x0) / (y1 - y0);
  const int stride = area_.width + 1;
  const int r0 = int(std::floor(ya)), r1 = std::min(int(std::ceil(yb)), area_.height);
  for (int r = r0; r < r1; ++r) {
    const double ys = std::max(ya, double(r)), ye = std::min(yb, double(r + 1));
    if (ye <= ys) continue;
    const double xs = x0 + (ys - y0) * dxdy, xe = x0 + (ye - y0) * dxdy;
    add_piece(acc_.data() + size_t(r) * size_t(stride), std::min(xs, xe), std::max(xs, xe), dir * (ye - ys));
  }
}

// One row's piece of an edge, spanning x in [xa, xb] with signed height d
// spread evenly over it (the edge is straight). In a column c, a sub-piece
// of height dd centred at c + f leaves dd * (1 - f) of area to its right in
// column c and dd in every column after: acc[c] += dd (1 - f), acc[c+1] += dd f.
void CoverageRaster::add_piece(float* row, double xa, double xb, double d) {
  const int w = area_.width;
  const double len = xb - xa;
  if (len < 1e-9) {
    const double x = std::clamp(0.5 * (xa + xb), 0.0, double(w));
    const int c = std::min(int(x), w - 1);
    const double f = x - c;
    row[c] += float(d * (1 - f));
    row[c + 1] += float(d * f);
    return;
  }
  const double per_x = d / len;
  if (xa < 0) {  // left of the area: full coverage to its right, all in column 0
    const double e = std::min(xb, 0.0);
    row[0] += float(per_x * (e - xa));
    xa = e;
  }
  const double xend = std::min(xb, double(w));  // right of the area: no pixel of it
  for (int c = int(std::floor(xa)); c < w && double(c) < xend; ++c) {
    const double u0 = std::max(xa, double(c)), u1 = std::min(xend, double(c + 1));
    if (u1 <= u0) continue;
    const double dd = per_x * (u1 - u0), f = 0.5 * (u0 + u1) - c;
    row[c] += float(dd * (1 - f));
    row[c + 1] += float(dd * f);
  }
}

void CoverageRaster::resolve(cv::Mat& coverage32f) {
  coverage32f.create(area_.size(), CV_32F);
  const int w = area_.width, stride = w + 1;
  for (int r = 0; r < area_.height; ++r) {
    float* a = acc_.data() + size_t(r) * size_t(stride);
    float* out = coverage32f.ptr<float>(r);
    float s = 0.f;
    for (int c = 0; c < w; ++c) {
      s += a[c];
      a[c] = 0.f;
      out[c] = std::min(1.f, std::abs(s));
    }
    a[w] = 0.f;
  }
}

}  // namespace multiscope::sim
