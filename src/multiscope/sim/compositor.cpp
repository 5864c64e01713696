#include "multiscope/sim/compositor.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/sim/defocus.h"

namespace multiscope::sim {

namespace {

cv::Rect pixel_bounds(const std::vector<Polygon>& polys) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Polygon& p : polys)
    for (const cv::Point2d& q : p)
      x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x), y1 = std::max(y1, q.y);
  if (x0 > x1) return {};
  // Pixel i covers [i - 0.5, i + 0.5); clamp far outside so ints cannot overflow.
  auto lo = [](double v) { return int(std::floor(std::clamp(v, -1e8, 1e8) + 0.5)); };
  const int ix0 = lo(x0), iy0 = lo(y0), ix1 = lo(x1) + 1, iy1 = lo(y1) + 1;
  return {ix0, iy0, ix1 - ix0, iy1 - iy0};
}

double effective_blur(double sigma_px) { return sigma_px >= kMinDefocusSigmaPx ? sigma_px : 0.0; }

// Layers [first, last) of one blur, already in pixels: composited into one
// patch, blurred, and the patch over the image.
void draw_group(const std::vector<std::vector<Polygon>>& layers_px, const std::vector<Layer>& layers, size_t first,
                size_t last, double blur_sigma_px, cv::Mat& image, CoverageRaster& raster) {
  std::vector<Polygon> all;
  for (size_t l = first; l < last; ++l) all.insert(all.end(), layers_px[l].begin(), layers_px[l].end());
  const bool blur = blur_sigma_px > 0;
  const int radius = defocus_radius_px(blur_sigma_px);
  const cv::Rect frame(0, 0, image.cols, image.rows);
  // The patch: the layers' pixels plus the blur's reach, but only what can
  // reach the frame.
  const cv::Rect reach(frame.x - radius, frame.y - radius, frame.width + 2 * radius, frame.height + 2 * radius);
  cv::Rect patch = pixel_bounds(all);
  patch = cv::Rect(patch.x - radius, patch.y - radius, patch.width + 2 * radius, patch.height + 2 * radius) & reach;
  if (patch.empty() || (patch & frame).empty()) return;

  cv::Mat colour = cv::Mat::zeros(patch.size(), CV_32F), alpha = cv::Mat::zeros(patch.size(), CV_32F), cov;
  for (size_t l = first; l < last; ++l) {
    const cv::Rect area = pixel_bounds(layers_px[l]) & patch;
    if (area.empty()) continue;
    raster.reset(area);
    for (const Polygon& q : layers_px[l]) raster.add_polygon(q);
    raster.resolve(cov);
    const float rad = layers[l].radiance;
    for (int y = 0; y < area.height; ++y) {
      const float* c = cov.ptr<float>(y);
      float* C = colour.ptr<float>(area.y - patch.y + y) + (area.x - patch.x);
      float* A = alpha.ptr<float>(area.y - patch.y + y) + (area.x - patch.x);
#pragma omp simd
      for (int x = 0; x < area.width; ++x) {
        C[x] += c[x] * (rad - C[x]);
        A[x] += c[x] * (1.f - A[x]);
      }
    }
  }
  if (blur) {
    defocus_blur(colour, blur_sigma_px, cv::BORDER_CONSTANT);
    defocus_blur(alpha, blur_sigma_px, cv::BORDER_CONSTANT);
  }
  const cv::Rect dst = patch & frame;
  for (int y = 0; y < dst.height; ++y) {
    const float* C = colour.ptr<float>(dst.y - patch.y + y) + (dst.x - patch.x);
    const float* A = alpha.ptr<float>(dst.y - patch.y + y) + (dst.x - patch.x);
    float* v = image.ptr<float>(dst.y + y) + dst.x;
#pragma omp simd
    for (int x = 0; x < dst.width; ++x) v[x] = v[x] * (1.f - A[x]) + C[x];
  }
}

}  // namespace

void draw_object(const ObjectShape& shape, const cv::Matx23d& m, const std::vector<double>& blur_sigma_px,
                 cv::Mat& image, CoverageRaster& raster) {
  CV_Assert(blur_sigma_px.size() == shape.surfaces.size());
  std::vector<std::vector<Polygon>> layers_px(shape.layers.size());
  for (size_t l = 0; l < shape.layers.size(); ++l)
    for (const Polygon& poly : shape.layers[l].polygons) {
      Polygon q;
      q.reserve(poly.size());
      for (const cv::Point2d& p : poly) q.push_back(apply(m, p));
      layers_px[l].push_back(std::move(q));
    }
  auto blur_of = [&](size_t l) { return effective_blur(blur_sigma_px[size_t(shape.layers[l].surface)]); };
  for (size_t first = 0; first < shape.layers.size();) {
    size_t last = first + 1;
    while (last < shape.layers.size() && blur_of(last) == blur_of(first)) ++last;
    draw_group(layers_px, shape.layers, first, last, blur_of(first), image, raster);
    first = last;
  }
}

}  // namespace multiscope::sim
