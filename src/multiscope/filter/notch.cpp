#include "multiscope/filter/notch.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/filter/spectrum.h"

namespace multiscope::filter {

namespace {
constexpr double kPi = 3.14159265358979323846;

void check_input(const cv::Mat& grey8, const NotchOptions& o) {
  if (grey8.empty() || grey8.type() != CV_8UC1) throw InputError("notch: expected a non-empty 8-bit grey image");
  if (grey8.cols < 16 || grey8.rows < 16) throw InputError("notch: image must be at least 16x16");
  if (o.mode == NotchMode::mask && o.mask.size() != grey8.size())
    throw InputError("notch: mask: the mask is " + std::to_string(o.mask.cols) + "x" + std::to_string(o.mask.rows) +
                     " but the image is " + std::to_string(grey8.cols) + "x" + std::to_string(grey8.rows));
}

// Certainty of each column (row): a Hann window, so that the padded
// transform has no jump at the image border to smear every peak along the
// axes (and its side lobes, 31 dB down, do not pass for peaks).
std::vector<float> certainty(int n) {
  std::vector<float> c(n);
  for (int i = 0; i < n; ++i) c[i] = float(0.5 - 0.5 * std::cos(2 * kPi * (i + 0.5) / n));
  return c;
}

// dst = the mean of each 3x3 neighbourhood of src (reflected border), one
// vectorisable pass (cv::blur is slow on float).
void box3_mean(const cv::Mat& src, cv::Mat& dst) {
  const int h = src.rows, w = src.cols;
  dst.create(h, w, CV_32F);
  std::vector<float> t(w + 2);
  for (int y = 0; y < h; ++y) {
    const float* a = src.ptr<float>(y > 0 ? y - 1 : 0);
    const float* b = src.ptr<float>(y);
    const float* c = src.ptr<float>(y + 1 < h ? y + 1 : h - 1);
    for (int x = 0; x < w; ++x) t[x + 1] = a[x] + b[x] + c[x];
    t[0] = t[1], t[w + 1] = t[w];
    float* o = dst.ptr<float>(y);
    for (int x = 0; x < w; ++x) o[x] = (t[x] + t[x + 1] + t[x + 2]) * (1.f / 9.f);
  }
}

// The smallest n >= need that FFTW transforms fast: a multiple of 8 with no
// prime factor above 7 (640 x 480 pads to 672 x 504: 1.2 ms forward and back
// against 1.4 ms at 720 x 540, cv::dft's optimal size, and 2.5 ms at 675 x
// 512). The opencv backend pads to cv::getOptimalDFTSize instead.
int fast_size(int need) {
  for (int n = (need + 7) / 8 * 8;; n += 8) {
    int m = n;
    for (int p : {2, 3, 5, 7})
      while (m % p == 0) m /= p;
    if (m == 1) return n;
  }
}

// 1 / (g * c)(x) for the Gaussian g of sigma_px, circular over `period`: the
// normalisation of normalised convolution along one axis.
std::vector<float> inverse_normaliser(const std::vector<float>& c, double sigma_px, int period) {
  const int n = int(c.size()), r = int(std::ceil(4 * sigma_px));
  std::vector<double> g(2 * r + 1);
  double gs = 0;
  for (int d = -r; d <= r; ++d) gs += g[d + r] = std::exp(-0.5 * d * d / (sigma_px * sigma_px));
  std::vector<float> out(n);
  for (int x = 0; x < n; ++x) {
    double a = 0;
    for (int d = -r; d <= r; ++d) {
      const int xx = (((x + d) % period) + period) % period;
      if (xx < n) a += g[d + r] * c[xx];
    }
    out[x] = float(gs / std::max(a, 1e-6 * gs));
  }
  return out;
}
}  // namespace

// Automatic and listed notches. The image times its certainty is zero-padded
// and transformed; the band-pass around the peaks (1 - the notches) gives the
// periodic noise times the certainty, smoothed by the notches' Gaussian
// envelope; dividing by the smoothed certainty (normalised convolution)
// makes the estimate right up to the borders, which a circular notch filter
// gets wrong by up to the noise amplitude wherever a period does not divide
// the image size.
struct NotchFilter::Padded {
  cv::Size image, transform;
  double width_bins = 0;
  std::unique_ptr<RealFft2d> fft;
  std::vector<float> cx, cy, nx, ny;
  cv::Mat power, logpow, background, keep;
  std::vector<float> row;

  Padded(cv::Size size, double width, FftBackend backend, FftPlanning planning) : image(size), width_bins(width) {
    const double sx = size.width / (2 * kPi * width), sy = size.height / (2 * kPi * width);  // envelope, px
    // Zero padding keeps the far side of the image, which the circular
    // transform wraps round, out of the envelope's reach; since the
    // certainty is small near the borders, 3/4 of a sigma is enough (1.5
    // sigmas gain 0.1 dB on the test gratings).
    auto pad = [backend](int need) {
      return backend == FftBackend::fftw ? fast_size(need) : cv::getOptimalDFTSize(need);
    };
    transform = {pad(size.width + int(std::ceil(0.75 * sx))), pad(size.height + int(std::ceil(0.75 * sy)))};
    fft = std::make_unique<RealFft2d>(transform, backend, planning);
    cx = certainty(size.width);
    cy = certainty(size.height);
    nx = inverse_normaliser(cx, sx, transform.width);
    ny = inverse_normaliser(cy, sy, transform.height);
    const float unscale = float(1.0 / (double(transform.width) * transform.height));  // of the inverse DFT
    for (float& v : nx) v *= unscale;
  }

  // Loads the image into the transform and takes it forward.
  void load(const cv::Mat& grey8) {
    cv::Mat& r = fft->real();
    const float mean = float(cv::mean(grey8)[0]);
    for (int y = 0; y < transform.height; ++y) {
      float* o = r.ptr<float>(y);
      if (y >= image.height) {
        std::fill(o, o + transform.width, 0.f);
        continue;
      }
      const uchar* in = grey8.ptr<uchar>(y);
      const float wy = cy[y];
      for (int x = 0; x < image.width; ++x) o[x] = (float(in[x]) - mean) * cx[x] * wy;
      std::fill(o + image.width, o + transform.width, 0.f);
    }
    fft->forward();
  }

  std::vector<SpectralPeak> search(const PeakSearchOptions& o) {
    const cv::Mat& half = fft->half();
    power.create(half.size(), CV_32F);
    for (int l = 0; l < half.rows; ++l) {
      const cv::Vec2f* z = half.ptr<cv::Vec2f>(l);
      float* p = power.ptr<float>(l);
      for (int k = 0; k < half.cols; ++k) p[k] = z[k][0] * z[k][0] + z[k][1] * z[k][1] + 1.f;
    }
    // The power of one bin of noise scatters like an exponential variable,
    // so that among 10^5 bins some stand 13 dB above the mean by chance; the
    // mean of 3x3 bins scatters far less, and a peak keeps most of its power.
    box3_mean(power, logpow);
    cv::log(logpow, logpow);
    return find_peaks(logpow, transform, image, o, width_bins, background);
  }

  cv::Mat filter(const cv::Mat& grey8, const std::vector<SpectralPeak>& peaks) {
    cv::Mat& half = fft->half();
    keep.create(half.size(), CV_32F);
    keep.setTo(1.f);
    const int w = transform.width, h = transform.height;
    const double su = double(image.width) / w, sv = double(image.height) / h;  // transform -> image bins
    const double reach = 4 * width_bins, inv2s2 = 0.5 / (width_bins * width_bins);
    for (const SpectralPeak& p : peaks)
      for (double s : {1.0, -1.0}) {
        const double cu = s * p.u_bins / su, cv_ = s * p.v_bins / sv;  // transform bins
        for (int k = int(std::ceil(cu - reach / su)); k <= int(std::floor(cu + reach / su)); ++k) {
          const int km = ((k % w) + w) % w;
          if (km > w / 2) continue;  // the conjugate centre notches its mirror
          const double du = (k - cu) * su;
          for (int l = int(std::ceil(cv_ - reach / sv)); l <= int(std::floor(cv_ + reach / sv)); ++l) {
            const double dv = (l - cv_) * sv, d2 = du * du + dv * dv;
            if (d2 < reach * reach) keep.at<float>(((l % h) + h) % h, km) *= float(1.0 - std::exp(-d2 * inv2s2));
          }
        }
      }
    for (int l = 0; l < half.rows; ++l) {  // the band-pass: what the notches take out
      cv::Vec2f* z = half.ptr<cv::Vec2f>(l);
      const float* g = keep.ptr<float>(l);
      for (int k = 0; k < half.cols; ++k) z[k] *= 1.f - g[k];
    }
    fft->inverse();
    cv::Mat out(image, CV_8U);
    const cv::Mat& noise = fft->real();
    row.resize(image.width);
    for (int y = 0; y < image.height; ++y) {
      const uchar* in = grey8.ptr<uchar>(y);
      const float* n = noise.ptr<float>(y);
      const float wy = ny[y];
      for (int x = 0; x < image.width; ++x) row[x] = float(in[x]) - n[x] * nx[x] * wy;
      cv::Mat(1, image.width, CV_32F, row.data()).convertTo(out.row(y), CV_8U);  // rounds and saturates, SIMD
    }
    return out;
  }
};

// The user's mask, on the image-size transform of the periodic component
// (spectrum.h), the smooth component added back unfiltered.
struct NotchFilter::Plain {
  std::unique_ptr<RealFft2d> fft;
  cv::Mat s, gain;

  cv::Mat filter(const cv::Mat& grey8, const cv::Mat& mask, FftBackend backend, FftPlanning planning) {
    const int w = grey8.cols, h = grey8.rows;
    if (!fft || fft->size() != grey8.size()) {
      fft = std::make_unique<RealFft2d>(grey8.size(), backend, planning);
      gain.release();
    }
    if (gain.empty()) {
      // A bin keeps the less of its own and its conjugate's mask value, so
      // painting either of a pair removes both.
      gain.create(h, w / 2 + 1, CV_32F);
      for (int l = 0; l < h; ++l)
        for (int k = 0; k <= w / 2; ++k) {
          const int x = (k + w / 2) % w, y = (l + h / 2) % h, xc = (w / 2 - k + w) % w, yc = (h / 2 - l + h) % h;
          gain.at<float>(l, k) = std::min(mask.at<uchar>(y, x), mask.at<uchar>(yc, xc)) / 255.f;
        }
    }
    grey8.convertTo(fft->real(), CV_32F);
    smooth_component_half(fft->real(), s);
    fft->forward();
    cv::Mat& half = fft->half();
    for (int l = 0; l < h; ++l) {  // s + gain * (u - s)
      cv::Vec2f* z = half.ptr<cv::Vec2f>(l);
      const cv::Vec2f* sm = s.ptr<cv::Vec2f>(l);
      const float* g = gain.ptr<float>(l);
      for (int k = 0; k < half.cols; ++k) z[k] = sm[k] + g[k] * (z[k] - sm[k]);
    }
    fft->inverse();
    cv::Mat out;
    fft->real().convertTo(out, CV_8U, 1.0 / (double(w) * h));
    return out;
  }
};

NotchFilter::NotchFilter(NotchOptions options, FftBackend backend, FftPlanning planning)
    : options_(std::move(options)), backend_(backend), planning_(planning) {
  if (!(options_.width_bins > 0)) throw InputError("notch: width: must be positive");
  if (options_.mode == NotchMode::mask && (options_.mask.empty() || options_.mask.type() != CV_8UC1))
    throw InputError("notch: mask: expected an 8-bit grey mask image");
}
NotchFilter::~NotchFilter() = default;
NotchFilter::NotchFilter(NotchFilter&&) noexcept = default;
NotchFilter& NotchFilter::operator=(NotchFilter&&) noexcept = default;

std::vector<SpectralPeak> NotchFilter::find(const cv::Mat& grey8) {
  check_input(grey8, options_);
  std::vector<SpectralPeak> peaks;
  if (options_.mode == NotchMode::listed) {
    for (const cv::Point2d& f : options_.at_bins) peaks.push_back(make_peak(f.x, f.y, grey8.size()));
  } else if (options_.mode == NotchMode::automatic) {
    if (!padded_ || padded_->image != grey8.size())
      padded_ = std::make_unique<Padded>(grey8.size(), options_.width_bins, backend_, planning_);
    padded_->load(grey8);
    peaks = padded_->search(options_.search);
  }
  return peaks;
}

cv::Mat NotchFilter::apply(const cv::Mat& grey8, std::vector<SpectralPeak>* removed) {
  check_input(grey8, options_);
  if (options_.mode == NotchMode::mask) {
    if (removed) removed->clear();
    if (!plain_) plain_ = std::make_unique<Plain>();
    return plain_->filter(grey8, options_.mask, backend_, planning_);
  }
  std::vector<SpectralPeak> peaks = find(grey8);  // automatic: loads the transform too
  if (removed) *removed = peaks;
  if (peaks.empty()) return grey8.clone();
  if (options_.mode == NotchMode::listed) {
    if (!padded_ || padded_->image != grey8.size())
      padded_ = std::make_unique<Padded>(grey8.size(), options_.width_bins, backend_, planning_);
    padded_->load(grey8);
  }
  return padded_->filter(grey8, peaks);
}

cv::Mat spectrum_display(const cv::Mat& grey8, FftBackend backend) {
  check_input(grey8, {});
  RealFft2d fft(grey8.size(), backend, FftPlanning::estimate);
  grey8.convertTo(fft.real(), CV_32F);
  cv::Mat s;
  smooth_component_half(fft.real(), s);
  fft.forward();
  fft.half() -= s;
  return centred_log_magnitude(fft.half(), grey8.size());
}

void mark_peaks(cv::Mat& display, const std::vector<SpectralPeak>& peaks, double radius_px) {
  const cv::Point2d c(display.cols / 2, display.rows / 2);
  const int r = std::max(2, int(std::lround(radius_px)));
  for (const SpectralPeak& p : peaks)
    for (double s : {1.0, -1.0}) {
      const cv::Point2d at = c + s * cv::Point2d(p.u_bins, p.v_bins);
      cv::circle(display, cv::Point(int(std::lround(at.x)), int(std::lround(at.y))), r, cv::Scalar(255), 1,
                 cv::LINE_AA);
    }
}

}  // namespace multiscope::filter
