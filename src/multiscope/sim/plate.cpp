#include "multiscope/sim/plate.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/sim/random.h"

namespace multiscope::sim {

namespace {

struct OctaveSpec {
  double texel_um;
  int tile_texels;  // a power of two, so every mip level stays periodic
  double weight;
};
// Fine grain for the high zoom, medium for all, coarse shading for the low
// zoom. Periods: 4.1, 16.4 and 16.4 mm.
constexpr OctaveSpec kOctaves[] = {{8.0, 512, 1.0}, {32.0, 512, 0.8}, {128.0, 128, 0.6}};

// White noise blurred by a Gaussian of this many texels: band-limited to
// features of a few texels, and smooth enough within one texel that bilinear
// interpolation of a magnified octave shows no texel grid.
constexpr double kNoiseSigmaTexels = 1.5;
constexpr int kNoiseRadius = 6;

// Output blocks are warped one by one, each from the tile shifted by whole
// periods so that the block's footprint starts inside it. With the tile
// extended periodically by kPadTexels on the right and bottom, the footprint
// never leaves the source and warpAffine stays on its fast path (its border
// path is four times slower). A block's footprint spans at most
// (w + h) sqrt(2) texels: mip levels keep texels within sqrt(2) of a pixel.
constexpr int kBlockW = 64, kBlockH = 32, kPadTexels = 140;

// Periodic band-limited noise, zero mean, unit standard deviation, n x n.
cv::Mat periodic_noise(int n, uint64_t seed) {
  Rng rng(seed);
  const float* normal = normal_quantiles().data();
  std::vector<float> white(size_t(n) * size_t(n));
  for (size_t i = 0; i < white.size(); i += 4) {  // n is a multiple of 4
    const uint64_t bits = rng.next();
    for (size_t k = 0; k < 4; ++k) white[i + k] = normal[(bits >> (16 * k)) & 0xFFFF];
  }
  // Wrapped margins make the blur periodic.
  const int r = kNoiseRadius, m = n + 2 * r;
  cv::Mat padded(m, m, CV_32F);
  for (int y = 0; y < m; ++y) {
    const float* src = white.data() + size_t((y - r + n) % n) * size_t(n);
    float* dst = padded.ptr<float>(y);
    for (int x = 0; x < m; ++x) dst[x] = src[(x - r + n) % n];
  }
  cv::GaussianBlur(padded, padded, cv::Size(2 * r + 1, 2 * r + 1), kNoiseSigmaTexels, kNoiseSigmaTexels,
                   cv::BORDER_REFLECT);
  cv::Mat tile = padded(cv::Rect(r, r, n, n));
  cv::Scalar mean, sd;
  cv::meanStdDev(tile, mean, sd);
  tile.convertTo(tile, CV_32F, 1.0 / std::max(sd[0], 1e-6), -mean[0] / std::max(sd[0], 1e-6));
  return tile;
}

// The tile extended periodically by kPadTexels on the right and bottom.
cv::Mat wrap_padded(const cv::Mat& tile) {
  const int n = tile.cols, m = n + kPadTexels;
  cv::Mat out(m, m, CV_32F);
  for (int y = 0; y < m; ++y) {
    const float* src = tile.ptr<float>(y % n);
    float* dst = out.ptr<float>(y);
    for (int x = 0; x < m; ++x) dst[x] = src[x % n];
  }
  return out;
}

cv::Matx23d invert(const cv::Matx23d& m) {
  const double det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
  const double a = m(1, 1) / det, b = -m(0, 1) / det, c = -m(1, 0) / det, d = m(0, 0) / det;
  return {a, b, -(a * m(0, 2) + b * m(1, 2)), c, d, -(c * m(0, 2) + d * m(1, 2))};
}

}  // namespace

PlateRenderer::PlateRenderer(const Plate& plate, uint64_t seed, const std::vector<geometry::ViewGeometry>& views)
    : plate_(plate), views_(views) {
  for (const auto& v : views_) um_from_px_.push_back(invert(v.px_from_um));
  if (plate_.contrast_grey <= 0) return;  // a flat plate needs neither tiles nor caches

  double norm = 0;
  for (const OctaveSpec& s : kOctaves) norm += s.weight * s.weight;
  for (size_t k = 0; k < std::size(kOctaves); ++k) {
    const OctaveSpec& s = kOctaves[k];
    Octave o;
    o.texel_um = s.texel_um;
    o.weight = plate_.contrast_grey * s.weight / std::sqrt(norm);
    int top = 0;
    for (int c = 0; c < int(views_.size()); ++c) top = std::max(top, mip_level(o, c));
    cv::Mat level = periodic_noise(s.tile_texels, stream_seed(seed, 0x706C617465ull, k));  // "plate"
    for (int l = 0; l <= top && level.cols >= 4; ++l) {
      o.mips.push_back(wrap_padded(level));
      cv::Mat half;  // INTER_AREA on an even size is the exact 2x2 mean: a box pyramid
      cv::resize(level, half, level.size() / 2, 0, 0, cv::INTER_AREA);
      level = half;
    }
    octaves_.push_back(std::move(o));
  }

  for (int c = 0; c < int(views_.size()); ++c) {
    const cv::Matx23d& m = views_[size_t(c)].px_from_um;
    const double r = plate_.cached_travel_um;
    Cache cache;
    cache.margin_px = {int(std::ceil(r * (std::abs(m(0, 0)) + std::abs(m(0, 1))))) + 2,
                       int(std::ceil(r * (std::abs(m(1, 0)) + std::abs(m(1, 1))))) + 2};
    const cv::Size size = views_[size_t(c)].size_px + cv::Size(2 * cache.margin_px.x, 2 * cache.margin_px.y);
    cache.grey8.create(size, CV_8U);
    // Block by block, so that no full-size float image is ever needed.
    cv::Mat strip;
    for (int y0 = 0; y0 < size.height; y0 += kBlockH) {
      const int h = std::min(kBlockH, size.height - y0);
      render_direct(c, {0, 0}, cv::Point(0, y0) - cache.margin_px, {size.width, h}, strip);
      strip.convertTo(cache.grey8(cv::Rect(0, y0, size.width, h)), CV_8U);
    }
    caches_.push_back(std::move(cache));
  }
}

int PlateRenderer::mip_level(const Octave& o, int camera) const {
  // The level whose texels are nearest the view's pixels in log scale.
  const double ratio = views_[size_t(camera)].um_per_px() / o.texel_um;
  return std::max(0, int(std::lround(std::log2(ratio))));
}

void PlateRenderer::render_direct(int camera, cv::Point2d stage_um, cv::Point origin_px, cv::Size size,
                                  cv::Mat& out32f) const {
  out32f.create(size, CV_32F);
  out32f.setTo(plate_.grey);
  if (octaves_.empty()) return;
  const cv::Matx23d& um = um_from_px_[size_t(camera)];
  cv::Mat block;
  for (const Octave& o : octaves_) {
    const int level = std::min(mip_level(o, camera), int(o.mips.size()) - 1);
    const cv::Mat& mip = o.mips[size_t(level)];
    const int period = mip.cols - kPadTexels;
    const double s = double(1 << level), k = 1.0 / (o.texel_um * s), c0 = (s - 1.0) / 2.0 / s;
    // out pixel q -> view px q + origin -> world um -> plate um (minus stage)
    // -> level-0 texel (centres at integers) -> level texel (box pyramid).
    const double a = k * um(0, 0), b = k * um(0, 1), c = k * um(1, 0), d = k * um(1, 1);
    const double tx = k * (um(0, 0) * origin_px.x + um(0, 1) * origin_px.y + um(0, 2) - stage_um.x) - c0;
    const double ty = k * (um(1, 0) * origin_px.x + um(1, 1) * origin_px.y + um(1, 2) - stage_um.y) - c0;
    for (int y0 = 0; y0 < size.height; y0 += kBlockH)
      for (int x0 = 0; x0 < size.width; x0 += kBlockW) {
        const int bw = std::min(kBlockW, size.width - x0), bh = std::min(kBlockH, size.height - y0);
        double bx = a * x0 + b * y0 + tx, by = c * x0 + d * y0 + ty;  // source of the block's first pixel
        // The footprint's smallest coordinates, moved by whole periods into the tile.
        const double minx = bx + std::min(0.0, a * (bw - 1)) + std::min(0.0, b * (bh - 1));
        const double miny = by + std::min(0.0, c * (bw - 1)) + std::min(0.0, d * (bh - 1));
        bx -= period * std::floor(minx / period);
        by -= period * std::floor(miny / period);
        const cv::Matx23d m(a, b, bx, c, d, by);
        cv::warpAffine(mip, block, cv::Mat(m), {bw, bh}, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_WRAP);
        cv::Mat roi = out32f(cv::Rect(x0, y0, bw, bh));
        cv::scaleAdd(block, o.weight, roi, roi);
      }
  }
}

void PlateRenderer::render(int camera, cv::Point2d stage_um, cv::Mat& out32f) const {
  const geometry::ViewGeometry& v = views_[size_t(camera)];
  if (caches_.empty()) {
    render_direct(camera, stage_um, {0, 0}, v.size_px, out32f);
    return;
  }
  const Cache& cache = caches_[size_t(camera)];
  const cv::Matx23d& m = v.px_from_um;
  // The stage move as a translation of the stage-0 image: view(p) = cache(p - A s).
  const double sx = cache.margin_px.x - (m(0, 0) * stage_um.x + m(0, 1) * stage_um.y);
  const double sy = cache.margin_px.y - (m(1, 0) * stage_um.x + m(1, 1) * stage_um.y);
  const double fx0 = std::floor(sx), fy0 = std::floor(sy);
  const int W = v.size_px.width, H = v.size_px.height;
  if (!(fx0 >= 0 && fy0 >= 0 && fx0 + W + 1 <= cache.grey8.cols && fy0 + H + 1 <= cache.grey8.rows)) {
    render_direct(camera, stage_um, {0, 0}, v.size_px, out32f);
    return;
  }
  const int ix = int(fx0), iy = int(fy0);
  const float fx = float(sx - fx0), fy = float(sy - fy0);
  const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
  out32f.create(v.size_px, CV_32F);
  for (int y = 0; y < H; ++y) {
    const uchar* a = cache.grey8.ptr<uchar>(iy + y) + ix;
    const uchar* b = cache.grey8.ptr<uchar>(iy + y + 1) + ix;
    float* o = out32f.ptr<float>(y);
#pragma omp simd
    for (int x = 0; x < W; ++x) o[x] = w00 * a[x] + w01 * a[x + 1] + w10 * b[x] + w11 * b[x + 1];
  }
}

}  // namespace multiscope::sim
