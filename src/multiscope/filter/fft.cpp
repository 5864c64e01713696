#include "multiscope/filter/fft.h"

#include <fftw3.h>

#include <mutex>

#include "multiscope/common/error.h"

namespace multiscope::filter {

const char* backend_name(FftBackend backend) { return backend == FftBackend::fftw ? "fftw" : "opencv"; }

namespace {
// FFTW's planner keeps process-wide tables and is not thread-safe; plan
// creation and destruction go through this one lock (execution needs none).
std::mutex& planner_lock() {
  static std::mutex m;
  return m;
}
}  // namespace

struct RealFft2d::Plans {
  float* real = nullptr;
  fftwf_complex* half = nullptr;
  fftwf_plan forward = nullptr, inverse = nullptr;
  ~Plans() {
    std::lock_guard<std::mutex> lock(planner_lock());
    if (forward) fftwf_destroy_plan(forward);
    if (inverse) fftwf_destroy_plan(inverse);
    fftwf_free(real);
    fftwf_free(half);
  }
};

RealFft2d::RealFft2d(cv::Size size, FftBackend backend, FftPlanning planning) : size_(size), backend_(backend) {
  if (size.width < 2 || size.height < 2) throw InputError("fft: image must be at least 2x2");
  const int hw = size.width / 2 + 1;
  if (backend == FftBackend::opencv) {
    real_.create(size, CV_32F);
    half_.create(size.height, hw, CV_32FC2);
    ccs_.create(size, CV_32F);
    return;
  }
  plans_ = std::make_unique<Plans>();
  Plans& p = *plans_;
  p.real = fftwf_alloc_real(size_t(size.width) * size.height);
  p.half = fftwf_alloc_complex(size_t(hw) * size.height);
  if (!p.real || !p.half) throw std::bad_alloc();
  {
    // FFTW_MEASURE times a few algorithms once per size (its wisdom then
    // makes later plans of the same size cheap); it scribbles on the buffers,
    // which hold nothing yet.
    const unsigned flags = planning == FftPlanning::measure ? FFTW_MEASURE : FFTW_ESTIMATE;
    std::lock_guard<std::mutex> lock(planner_lock());
    p.forward = fftwf_plan_dft_r2c_2d(size.height, size.width, p.real, p.half, flags);
    p.inverse = fftwf_plan_dft_c2r_2d(size.height, size.width, p.half, p.real, flags);
  }
  if (!p.forward || !p.inverse) throw std::runtime_error("fft: FFTW could not plan the transform");
  real_ = cv::Mat(size, CV_32F, p.real);
  half_ = cv::Mat(size.height, hw, CV_32FC2, p.half);
}

RealFft2d::~RealFft2d() = default;

void RealFft2d::forward() {
  if (backend_ == FftBackend::fftw) {
    fftwf_execute(plans_->forward);
    return;
  }
  cv::dft(real_, ccs_, 0);
  ccs_to_half(ccs_, half_);
}

void RealFft2d::inverse() {
  if (backend_ == FftBackend::fftw) {
    fftwf_execute(plans_->inverse);
    return;
  }
  half_to_ccs(half_, ccs_);
  cv::dft(ccs_, real_, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT);
}

// cv::dft's CCS for a real W x H image: each row is transformed to
// [Re0, Re1, Im1, Re2, Im2, ..., (Re W/2 if W even)]; then column 0 (and
// column W-1 for even W), which are real, are packed the same way down the
// column, and the other column pairs (Re_u, Im_u) hold the complex F(u, v).
void ccs_to_half(const cv::Mat& ccs, cv::Mat& half) {
  const int w = ccs.cols, h = ccs.rows, hw = w / 2 + 1;
  half.create(h, hw, CV_32FC2);
  const int inner_end = (w % 2 == 0) ? w / 2 : hw;  // u with a complex column pair
  for (int v = 0; v < h; ++v) {
    const float* c = ccs.ptr<float>(v);
    cv::Vec2f* o = half.ptr<cv::Vec2f>(v);
    for (int u = 1; u < inner_end; ++u) o[u] = {c[2 * u - 1], c[2 * u]};
  }
  auto unpack_column = [&](int col, int u) {
    half.at<cv::Vec2f>(0, u) = {ccs.at<float>(0, col), 0.f};
    for (int v = 1; v < (h + 1) / 2; ++v) {
      const float re = ccs.at<float>(2 * v - 1, col), im = ccs.at<float>(2 * v, col);
      half.at<cv::Vec2f>(v, u) = {re, im};
      half.at<cv::Vec2f>(h - v, u) = {re, -im};
    }
    if (h % 2 == 0) half.at<cv::Vec2f>(h / 2, u) = {ccs.at<float>(h - 1, col), 0.f};
  };
  unpack_column(0, 0);
  if (w % 2 == 0) unpack_column(w - 1, w / 2);
}

void half_to_ccs(const cv::Mat& half, cv::Mat& ccs) {
  const int h = half.rows, hw = half.cols;
  CV_Assert(ccs.rows == h && ccs.type() == CV_32F && ccs.cols / 2 + 1 == hw);
  const int w = ccs.cols;
  const int inner_end = (w % 2 == 0) ? w / 2 : hw;
  for (int v = 0; v < h; ++v) {
    const cv::Vec2f* in = half.ptr<cv::Vec2f>(v);
    float* c = ccs.ptr<float>(v);
    for (int u = 1; u < inner_end; ++u) c[2 * u - 1] = in[u][0], c[2 * u] = in[u][1];
  }
  auto pack_column = [&](int col, int u) {
    ccs.at<float>(0, col) = half.at<cv::Vec2f>(0, u)[0];
    for (int v = 1; v < (h + 1) / 2; ++v) {
      const cv::Vec2f z = half.at<cv::Vec2f>(v, u);
      ccs.at<float>(2 * v - 1, col) = z[0];
      ccs.at<float>(2 * v, col) = z[1];
    }
    if (h % 2 == 0) ccs.at<float>(h - 1, col) = half.at<cv::Vec2f>(h / 2, u)[0];
  };
  pack_column(0, 0);
  if (w % 2 == 0) pack_column(w - 1, w / 2);
}

}  // namespace multiscope::filter
