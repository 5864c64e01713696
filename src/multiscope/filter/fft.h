#pragma once
// A real 2-D DFT of one image size, forward and inverse, through FFTW3 or
// cv::dft. Both give the same half spectrum layout (FFTW's r2c): rows = image
// rows (v = 0..H-1), columns u = 0..W/2, F(u, v) = sum f(x, y) e^{-2 pi i (ux/W
// + vy/H)}; the other half is the complex conjugate, F(-u, -v) = conj F(u, v).
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

namespace multiscope::filter {

enum class FftBackend { fftw, opencv };
const char* backend_name(FftBackend backend);

// How hard FFTW plans: `measure` times candidate algorithms once per size
// (about a second; worth it for a camera stream), `estimate` guesses (a few
// ms to plan, transforms 20-40 % slower; for one-shot tools).
enum class FftPlanning { estimate, measure };

// Plans (FFTW) and buffers for one size; not thread-safe, one per thread.
class RealFft2d {
 public:
  RealFft2d(cv::Size size, FftBackend backend = FftBackend::fftw, FftPlanning planning = FftPlanning::measure);
  ~RealFft2d();
  RealFft2d(const RealFft2d&) = delete;
  RealFft2d& operator=(const RealFft2d&) = delete;

  cv::Size size() const { return size_; }
  FftBackend backend() const { return backend_; }
  // CV_32F, size(): input of forward(), output of inverse(). Write into it
  // (copyTo / convertTo of the same size and type), never reassign it.
  cv::Mat& real() { return real_; }
  // CV_32FC2, rows x (cols/2 + 1): output of forward(), input of inverse().
  cv::Mat& half() { return half_; }

  void forward();  // real() -> half(), unnormalised
  void inverse();  // half() -> real(), unnormalised (W*H times the image); half() is destroyed

 private:
  struct Plans;
  cv::Size size_;
  FftBackend backend_;
  cv::Mat real_, half_, ccs_;  // ccs_: cv::dft's packed layout
  std::unique_ptr<Plans> plans_;
};

// The same 2-D real DFT (FFTW only) when the half spectrum is wanted on a
// few of its columns: every row is transformed, but only the chosen columns
// down the image (a notch band covers a few dozen of the 337 columns of a
// 672-wide transform, so this costs about 60 % of the full pair). Rows at or
// past `rows` are taken as zero (the zero padding) on the way in and not
// computed on the way out.
class ColumnSubsetFft {
 public:
  ColumnSubsetFft(cv::Size size, FftPlanning planning = FftPlanning::measure);
  ~ColumnSubsetFft();
  ColumnSubsetFft(const ColumnSubsetFft&) = delete;
  ColumnSubsetFft& operator=(const ColumnSubsetFft&) = delete;

  cv::Size size() const { return size_; }
  // Columns u of the half spectrum (0..W/2, each once), in any order.
  void set_columns(const std::vector<int>& u);
  const std::vector<int>& columns() const { return u_; }
  // CV_32F, size(): input of forward(), output of inverse().
  cv::Mat& real() { return real_; }
  // CV_32FC2, columns().size() x H: row j is column columns()[j] of the half
  // spectrum, v = 0..H-1. Output of forward(), input of inverse() (destroyed).
  cv::Mat& spectrum() { return spectrum_; }

  void forward(int rows);  // real() -> spectrum(), unnormalised
  void inverse(int rows);  // spectrum() -> real() rows 0..rows-1, the other columns taken as zero

 private:
  struct Plans;
  cv::Size size_;
  std::vector<int> u_;
  cv::Mat real_, spectrum_;
  std::unique_ptr<Plans> plans_;
};

// cv::dft's packed CCS layout <-> the half layout (used by the opencv backend).
void ccs_to_half(const cv::Mat& ccs, cv::Mat& half);
void half_to_ccs(const cv::Mat& half, cv::Mat& ccs);

}  // namespace multiscope::filter
