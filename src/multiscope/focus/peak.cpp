#include "multiscope/focus/peak.h"

#include <algorithm>
#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::focus {

namespace {
// Vertex of the parabola through three points, or NaN when it has no maximum.
double vertex3(double x0, double y0, double x1, double y1, double x2, double y2) {
  const double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1);
  const double c = (d12 - d01) / (x2 - x0);  // half the second derivative
  if (!(c < 0)) return NAN;
  return 0.5 * (x0 + x1) - d01 / (2 * c);
}
}  // namespace

Peak interpolate_peak(const std::vector<double>& x, const std::vector<double>& s) {
  if (x.empty() || x.size() != s.size()) throw InputError("peak: need as many positions as samples, at least one");
  for (size_t i = 1; i < x.size(); ++i)
    if (!(x[i] > x[i - 1])) throw InputError("peak: positions must be strictly ascending");
  Peak p;
  p.index = int(std::max_element(s.begin(), s.end()) - s.begin());
  p.position = x[size_t(p.index)];
  const size_t i = size_t(p.index);
  if (i == 0 || i + 1 == x.size() || !(s[i - 1] < s[i] || s[i + 1] < s[i])) return p;
  p.bracketed = true;
  const bool logs = s[i - 1] > 0 && s[i] > 0 && s[i + 1] > 0;
  auto f = [&](size_t k) { return logs ? std::log(s[k]) : s[k]; };
  const double v = vertex3(x[i - 1], f(i - 1), x[i], f(i), x[i + 1], f(i + 1));
  if (std::isfinite(v)) p.position = std::clamp(v, x[i - 1], x[i + 1]);
  return p;
}

LogParabola fit_log_parabola(const std::vector<double>& x, const std::vector<double>& s) {
  LogParabola r;
  if (x.size() != s.size() || x.size() < 3) return r;
  double x0 = 0;
  for (double v : x) x0 += v;
  x0 /= double(x.size());
  // Normal equations of [1, u, u^2] with u = x - x0, in a scale where they stay well conditioned.
  double scale = 0;
  for (double v : x) scale = std::max(scale, std::abs(v - x0));
  if (!(scale > 0)) return r;
  double m[3][4] = {};
  for (size_t k = 0; k < x.size(); ++k) {
    if (!(s[k] > 0)) return r;
    const double u = (x[k] - x0) / scale, y = std::log(s[k]);
    const double row[3] = {1, u, u * u};
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) m[a][b] += row[a] * row[b];
      m[a][3] += row[a] * y;
    }
  }
  // Gaussian elimination with partial pivoting.
  for (int c = 0; c < 3; ++c) {
    int p = c;
    for (int k = c + 1; k < 3; ++k)
      if (std::abs(m[k][c]) > std::abs(m[p][c])) p = k;
    if (std::abs(m[p][c]) < 1e-12) return r;
    for (int k = 0; k < 4; ++k) std::swap(m[c][k], m[p][k]);
    for (int k = c + 1; k < 3; ++k) {
      const double f = m[k][c] / m[c][c];
      for (int j = c; j < 4; ++j) m[k][j] -= f * m[c][j];
    }
  }
  double coef[3];
  for (int c = 2; c >= 0; --c) {
    double v = m[c][3];
    for (int j = c + 1; j < 3; ++j) v -= m[c][j] * coef[j];
    coef[c] = v / m[c][c];
  }
  const double a = coef[0], b = coef[1] / scale, c = coef[2] / (scale * scale);
  if (!(c < 0)) return r;
  r.ok = true;
  r.vertex = x0 - b / (2 * c);
  r.width = 1 / std::sqrt(-2 * c);
  r.peak = std::exp(a - b * b / (4 * c));
  return r;
}

}  // namespace multiscope::focus
