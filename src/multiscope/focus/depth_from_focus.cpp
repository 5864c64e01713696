#include "multiscope/focus/depth_from_focus.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/focus/peak.h"

namespace multiscope::focus {

namespace {

// The local focus measure of an 8-bit frame: the squared Sobel gradient of
// the frame smoothed by smooth_px, box-averaged over window x window pixels.
// The smoothing keeps sensor noise, which does not defocus, from drowning a
// fine texture's signal: the plate's finest grain, 2.5 px across in the high
// zoom, loses only a quarter of its gradient energy 125 um out of focus.
cv::Mat local_focus(const cv::Mat& frame, const DepthOptions& o) {
  cv::Mat f, dx, dy;
  frame.convertTo(f, CV_32F);
  if (o.smooth_px > 0) cv::GaussianBlur(f, f, {}, o.smooth_px, o.smooth_px, cv::BORDER_REPLICATE);
  cv::Sobel(f, dx, CV_32F, 1, 0, 3, 1, 0, cv::BORDER_REPLICATE);
  cv::Sobel(f, dy, CV_32F, 0, 1, 3, 1, 0, cv::BORDER_REPLICATE);
  cv::Mat g = dx.mul(dx) + dy.mul(dy);
  cv::boxFilter(g, g, CV_32F, {o.window_px, o.window_px}, {-1, -1}, true, cv::BORDER_REPLICATE);
  return g;
}

void check_stack(const FocusStack& s, const DepthOptions& o) {
  if (s.frames.size() < 3 || s.frames.size() != s.z_um.size())
    throw InputError("depth from focus: need at least three frames, one z each");
  for (size_t k = 0; k < s.frames.size(); ++k) {
    if (s.frames[k].type() != CV_8UC1 || s.frames[k].size() != s.frames[0].size() || s.frames[k].empty())
      throw InputError("depth from focus: the frames must be 8-bit grey, all one size");
    if (!std::isfinite(s.z_um[k]) || (k > 0 && !(s.z_um[k] > s.z_um[k - 1])))
      throw InputError("depth from focus: z must be finite and strictly ascending");
  }
  if (o.window_px < 1 || o.window_px % 2 == 0)
    throw InputError("depth from focus: the window must be odd and positive");
  if (!(o.min_confidence >= 0) || o.min_confidence > 1)
    throw InputError("depth from focus: the minimum confidence must be in [0, 1]");
}

// Vertex of the parabola through (x0,y0), (x1,y1), (x2,y2), kept between x0 and x2 (x1 if it has no maximum).
double vertex3(double x0, double y0, double x1, double y1, double x2, double y2) {
  const double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1), c = (d12 - d01) / (x2 - x0);
  if (!(c < 0)) return x1;
  return std::clamp(0.5 * (x0 + x1) - d01 / (2 * c), x0, x2);
}

}  // namespace

DepthMap depth_from_focus(const FocusStack& stack, const DepthOptions& o) {
  check_stack(stack, o);
  const cv::Size size = stack.frames[0].size();
  const int K = int(stack.frames.size());
  // Per pixel, carried through the stack: the best value, its index, its
  // neighbours' values and the lowest value seen.
  cv::Mat best(size, CV_32F, cv::Scalar(-1)), left(size, CV_32F, cv::Scalar(0)), right(size, CV_32F, cv::Scalar(0));
  cv::Mat floor(size, CV_32F, cv::Scalar(std::numeric_limits<float>::max())), index(size, CV_32S, cv::Scalar(-1));
  DepthMap m;
  m.all_in_focus = stack.frames[0].clone();
  cv::Mat prev;
  for (int k = 0; k < K; ++k) {
    const cv::Mat f = local_focus(stack.frames[size_t(k)], o);
    for (int y = 0; y < size.height; ++y) {
      const float* F = f.ptr<float>(y);
      const float* P = k > 0 ? prev.ptr<float>(y) : nullptr;
      const uint8_t* img = stack.frames[size_t(k)].ptr<uint8_t>(y);
      float *B = best.ptr<float>(y), *L = left.ptr<float>(y), *R = right.ptr<float>(y), *Fl = floor.ptr<float>(y);
      int* I = index.ptr<int>(y);
      uint8_t* aif = m.all_in_focus.ptr<uint8_t>(y);
      for (int x = 0; x < size.width; ++x) {
        if (I[x] == k - 1) R[x] = F[x];  // the best's right neighbour
        Fl[x] = std::min(Fl[x], F[x]);
        if (F[x] > B[x]) {
          B[x] = F[x], I[x] = k, L[x] = P ? P[x] : 0.f, R[x] = 0.f;
          aif[x] = img[x];
        }
      }
    }
    prev = f;
  }
  m.height_um.create(size, CV_32F);
  m.confidence.create(size, CV_32F);
  const std::vector<double>& z = stack.z_um;
  for (int y = 0; y < size.height; ++y) {
    const float *B = best.ptr<float>(y), *L = left.ptr<float>(y), *R = right.ptr<float>(y), *Fl = floor.ptr<float>(y);
    const int* I = index.ptr<int>(y);
    float *H = m.height_um.ptr<float>(y), *C = m.confidence.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      const int i = I[x];
      C[x] = B[x] > 0 ? 1.f - Fl[x] / B[x] : 0.f;
      if (i <= 0 || i >= K - 1 || C[x] < o.min_confidence || !(L[x] > 0) || !(R[x] > 0)) {
        H[x] = NAN;
        continue;
      }
      H[x] = float(
          vertex3(z[size_t(i - 1)], std::log(L[x]), z[size_t(i)], std::log(B[x]), z[size_t(i + 1)], std::log(R[x])));
    }
  }
  return m;
}

std::vector<FocusStack> sweep_stacks(FocusIO& io, const std::vector<double>& z_um, const ZMoveOptions& move,
                                     double* time_s) {
  check(io);
  for (size_t k = 0; k < z_um.size(); ++k) {
    if (!std::isfinite(z_um[k]) || (k > 0 && !(z_um[k] > z_um[k - 1])))
      throw InputError("sweep: z must be finite and strictly ascending");
    if (clamp_to_travel(*io.stage, z_um[k]) != z_um[k])
      throw InputError("sweep: z " + std::to_string(z_um[k]) + " um is outside the stage's z travel");
  }
  std::vector<FocusStack> stacks(size_t(camera_count(io)));
  double t = 0;
  for (double z : z_um) {
    t += move_z_and_settle(io, z, move);
    const camera::CameraCapture c = capture(io);
    const double at = capture_z_um(c, *io.stage);
    for (size_t v = 0; v < stacks.size(); ++v) {
      stacks[v].z_um.push_back(at);
      stacks[v].frames.push_back(c.raw[v].image);
    }
  }
  if (time_s) *time_s = t;
  return stacks;
}

double median_height_um(const DepthMap& map, const cv::Mat& mask) {
  std::vector<float> h;
  for (int y = 0; y < map.height_um.rows; ++y) {
    const float* H = map.height_um.ptr<float>(y);
    const uint8_t* M = mask.empty() ? nullptr : mask.ptr<uint8_t>(y);
    for (int x = 0; x < map.height_um.cols; ++x)
      if ((!M || M[x]) && std::isfinite(H[x])) h.push_back(H[x]);
  }
  if (h.empty()) return NAN;
  std::nth_element(h.begin(), h.begin() + long(h.size() / 2), h.end());
  return h[h.size() / 2];
}

double surface_height_um(const FocusStack& stack, const Region& region, Measure measure) {
  if (stack.frames.size() < 3 || stack.frames.size() != stack.z_um.size())
    throw InputError("surface height: need at least three frames, one z each");
  std::vector<double> s;
  for (const cv::Mat& f : stack.frames) s.push_back(sharpness(f, measure, region));
  const Peak p = interpolate_peak(stack.z_um, s);
  if (!p.bracketed) return NAN;
  // The least-squares Gaussian through the best sample and three either side.
  std::vector<double> z, v;
  for (int k = std::max(0, p.index - 3); k <= std::min(int(s.size()) - 1, p.index + 3); ++k)
    z.push_back(stack.z_um[size_t(k)]), v.push_back(s[size_t(k)]);
  const LogParabola g = fit_log_parabola(z, v);
  return g.ok && g.vertex >= z.front() && g.vertex <= z.back() ? g.vertex : p.position;
}

}  // namespace multiscope::focus
