#include "multiscope/filter/fft.h"

#include <fftw3.h>

#include <algorithm>
#include <mutex>
#include <stdexcept>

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

// Rows and columns kept 32-byte aligned (FFTW's new-array execution needs
// the alignment its plans were made for).
struct ColumnSubsetFft::Plans {
  float* real = nullptr;         // H rows of row_floats
  fftwf_complex* row = nullptr;  // one row of the half spectrum
  fftwf_complex* columns = nullptr;
  int row_floats = 0, column_len = 0, capacity = 0;
  fftwf_plan row_forward = nullptr, row_inverse = nullptr, column_forward = nullptr, column_inverse = nullptr;
  ~Plans() {
    std::lock_guard<std::mutex> lock(planner_lock());
    for (fftwf_plan p : {row_forward, row_inverse, column_forward, column_inverse})
      if (p) fftwf_destroy_plan(p);
    fftwf_free(real);
    fftwf_free(row);
    fftwf_free(columns);
  }
};

ColumnSubsetFft::ColumnSubsetFft(cv::Size size, FftPlanning planning) : size_(size) {
  if (size.width < 2 || size.height < 2) throw InputError("fft: image must be at least 2x2");
  plans_ = std::make_unique<Plans>();
  Plans& p = *plans_;
  const int hw = size.width / 2 + 1;
  p.row_floats = (size.width + 7) / 8 * 8;
  p.column_len = (size.height + 3) / 4 * 4;
  p.capacity = 1;
  p.real = fftwf_alloc_real(size_t(p.row_floats) * size.height);
  p.row = fftwf_alloc_complex(size_t(hw));
  p.columns = fftwf_alloc_complex(size_t(p.column_len));
  if (!p.real || !p.row || !p.columns) throw std::bad_alloc();
  {
    const unsigned flags = planning == FftPlanning::measure ? FFTW_MEASURE : FFTW_ESTIMATE;
    std::lock_guard<std::mutex> lock(planner_lock());
    p.row_forward = fftwf_plan_dft_r2c_1d(size.width, p.real, p.row, flags);
    p.row_inverse = fftwf_plan_dft_c2r_1d(size.width, p.row, p.real, flags);
    p.column_forward = fftwf_plan_dft_1d(size.height, p.columns, p.columns, FFTW_FORWARD, flags);
    p.column_inverse = fftwf_plan_dft_1d(size.height, p.columns, p.columns, FFTW_BACKWARD, flags);
  }
  for (fftwf_plan q : {p.row_forward, p.row_inverse, p.column_forward, p.column_inverse})
    if (!q) throw std::runtime_error("fft: FFTW could not plan the transform");
  real_ = cv::Mat(size, CV_32F, p.real, size_t(p.row_floats) * sizeof(float));
  spectrum_ = cv::Mat(0, size.height, CV_32FC2);
}

ColumnSubsetFft::~ColumnSubsetFft() = default;

void ColumnSubsetFft::set_columns(const std::vector<int>& u) {
  Plans& p = *plans_;
  for (int k : u)
    if (k < 0 || k > size_.width / 2) throw std::out_of_range("fft: column out of the half spectrum");
  if (int(u.size()) > p.capacity) {
    fftwf_complex* c = fftwf_alloc_complex(size_t(p.column_len) * u.size());
    if (!c) throw std::bad_alloc();
    fftwf_free(p.columns);
    p.columns = c;
    p.capacity = int(u.size());
  }
  u_ = u;
  spectrum_ = cv::Mat(int(u.size()), size_.height, CV_32FC2, p.columns, size_t(p.column_len) * sizeof(fftwf_complex));
}

void ColumnSubsetFft::forward(int rows) {
  Plans& p = *plans_;
  rows = std::clamp(rows, 0, size_.height);
  const int n = int(u_.size());
  for (int y = 0; y < rows; ++y) {
    fftwf_execute_dft_r2c(p.row_forward, p.real + size_t(y) * p.row_floats, p.row);
    for (int j = 0; j < n; ++j) {
      fftwf_complex& c = p.columns[size_t(j) * p.column_len + y];
      c[0] = p.row[u_[j]][0], c[1] = p.row[u_[j]][1];
    }
  }
  for (int j = 0; j < n; ++j) {
    fftwf_complex* c = p.columns + size_t(j) * p.column_len;
    std::fill(&c[rows][0], &c[size_.height][0], 0.f);
    fftwf_execute_dft(p.column_forward, c, c);
  }
}

void ColumnSubsetFft::inverse(int rows) {
  Plans& p = *plans_;
  rows = std::clamp(rows, 0, size_.height);
  const int n = int(u_.size()), hw = size_.width / 2 + 1;
  for (int j = 0; j < n; ++j)
    fftwf_execute_dft(p.column_inverse, p.columns + size_t(j) * p.column_len, p.columns + size_t(j) * p.column_len);
  for (int y = 0; y < rows; ++y) {
    std::fill(&p.row[0][0], &p.row[hw][0], 0.f);  // c2r destroys its input
    for (int j = 0; j < n; ++j) {
      const fftwf_complex& c = p.columns[size_t(j) * p.column_len + y];
      p.row[u_[j]][0] = c[0], p.row[u_[j]][1] = c[1];
    }
    fftwf_execute_dft_c2r(p.row_inverse, p.row, p.real + size_t(y) * p.row_floats);
  }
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
