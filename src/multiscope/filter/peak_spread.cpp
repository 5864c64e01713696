#include "multiscope/filter/peak_spread.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

namespace multiscope::filter {

namespace {
constexpr double kPi = 3.14159265358979323846;
using Phasor = std::complex<double>;

std::vector<float> hann(int n) {
  std::vector<float> w(static_cast<size_t>(n), 0.f);
  for (int i = 0; i < n; ++i) w[size_t(i)] = float(0.5 - 0.5 * std::cos(2 * kPi * (i + 0.5) / n));
  return w;
}

// The frame cut into tiles, each tile mean-free and under its Hann window:
// what every peak's demodulation reads (made once per search).
struct Tiles {
  int nx = 0, ny = 0, w = 0, h = 0;
  cv::Mat d;              // CV_32F, tiles_x * w by tiles_y * h
  std::vector<float> wy;  // the window down a tile
  double weight = 0;      // the window's sum over a tile

  Tiles(const cv::Mat& grey8, const SpreadOptions& opt)
      : nx(opt.tiles_x), ny(opt.tiles_y), w(grey8.cols / opt.tiles_x), h(grey8.rows / opt.tiles_y) {
    if (w < 8 || h < 8) return;
    const std::vector<float> wx = hann(w);
    wy = hann(h);
    double sx = 0, sy = 0;
    for (float v : wx) sx += v;
    for (float v : wy) sy += v;
    weight = sx * sy;
    d.create(ny * h, nx * w, CV_32F);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const cv::Rect r(i * w, j * h, w, h);
        const float mean = float(cv::mean(grey8(r))[0]);
        for (int y = 0; y < h; ++y) {
          const uchar* p = grey8.ptr<uchar>(r.y + y) + r.x;
          float* o = d.ptr<float>(r.y + y) + r.x;
          for (int x = 0; x < w; ++x) o[x] = wx[size_t(x)] * (float(p[x]) - mean);
        }
      }
  }
  bool usable() const { return !d.empty() && nx * ny >= 2; }

  // Every tile's phasor at (fx, fy) cycles/px, phases in frame coordinates.
  std::vector<Phasor> phasors(double fx, double fy) const {
    std::vector<float> c(size_t(d.cols)), s(size_t(d.cols));
    for (int x = 0; x < d.cols; ++x)
      c[size_t(x)] = float(std::cos(2 * kPi * fx * x)), s[size_t(x)] = float(-std::sin(2 * kPi * fx * x));
    std::vector<Phasor> out(size_t(nx * ny), Phasor(0));
    for (int y = 0; y < d.rows; ++y) {
      const float* row = d.ptr<float>(y);
      const Phasor ey = std::polar(double(wy[size_t(y % h)]), -2 * kPi * fy * y);
      for (int i = 0; i < nx; ++i) {
        float re = 0, im = 0;
        const int x0 = i * w;
#pragma omp simd reduction(+ : re, im)
        for (int x = x0; x < x0 + w; ++x) re += row[x] * c[size_t(x)], im += row[x] * s[size_t(x)];
        out[size_t((y / h) * nx + i)] += Phasor(re, im) * ey;
      }
    }
    for (Phasor& p : out) p /= weight;
    return out;
  }
};

double spread_of(const Tiles& t, const SpectralPeak& peak, cv::Size image) {
  std::vector<Phasor> tiles = t.phasors(peak.u_bins / image.width, peak.v_bins / image.height);
  Phasor all = 0;
  for (const Phasor& p : tiles) all += p;
  all /= double(tiles.size());
  if (!(std::norm(all) > 0)) return 0.0;
  // The weaker half: where detail confined to part of the frame is absent.
  std::sort(tiles.begin(), tiles.end(), [](const Phasor& a, const Phasor& b) { return std::norm(a) < std::norm(b); });
  const size_t half = tiles.size() / 2;
  Phasor weak = 0;
  for (size_t k = 0; k < half; ++k) weak += tiles[k];
  weak /= double(half);
  // Its mean along the frame's: a grating's tiles agree in phase, so it stays
  // near 1; random phases (texture, sensor noise) average towards 0 along
  // it, where their length would not.
  return (weak * std::conj(all)).real() / std::norm(all);
}
}  // namespace

double peak_spread(const cv::Mat& grey8, const SpectralPeak& peak, const SpreadOptions& o) {
  CV_Assert(grey8.type() == CV_8UC1 && o.tiles_x >= 1 && o.tiles_y >= 1);
  const Tiles t(grey8, o);
  return t.usable() ? spread_of(t, peak, grey8.size()) : 1.0;
}

std::vector<SpectralPeak> spread_peaks(const cv::Mat& grey8, const std::vector<SpectralPeak>& peaks, double min_spread,
                                       const SpreadOptions& o) {
  CV_Assert(grey8.type() == CV_8UC1 && o.tiles_x >= 1 && o.tiles_y >= 1);
  if (min_spread <= 0 || peaks.empty()) return peaks;
  const Tiles t(grey8, o);
  if (!t.usable()) return peaks;
  std::vector<SpectralPeak> out;
  for (const SpectralPeak& p : peaks)
    if (spread_of(t, p, grey8.size()) >= min_spread) out.push_back(p);
  return out;
}

}  // namespace multiscope::filter
