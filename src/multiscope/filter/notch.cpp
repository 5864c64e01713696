#include "multiscope/filter/notch.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/filter/peak_spread.h"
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

// dst = the mean of each 3x3 neighbourhood of a half spectrum src (rows:
// the transform's h rows, cols: w/2 + 1) of a transform w wide, with the
// spectrum's own neighbours: rows wrap round, and left of column 0 (right of
// column w/2) lie the conjugates, (-k, -l). A mirror or replicated border
// there would make the power on the axes lopsided, so that a peak on or next
// to an axis (stripes along the rows or columns) is not the maximum of its
// neighbourhood. One vectorisable pass (cv::blur is slow on float).
void spectral_box3_mean(const cv::Mat& src, cv::Mat& dst, int w) {
  const int h = src.rows, hw = src.cols;
  dst.create(h, hw, CV_32F);
  cv::Mat ext(h + 2, hw + 2, CV_32F);  // one bin round, in spectral order
  for (int y = -1; y <= h; ++y) {
    const int l = ((y % h) + h) % h, lc = (h - l) % h;  // the row and its conjugate row
    float* o = ext.ptr<float>(y + 1);
    std::copy_n(src.ptr<float>(l), hw, o + 1);
    o[0] = src.at<float>(lc, std::min(1, hw - 1));       // (-1, l) = conj (1, -l)
    o[hw + 1] = src.at<float>(lc, std::max(0, w - hw));  // (w/2 + 1, l) = conj (w - w/2 - 1, -l)
  }
  std::vector<float> t(hw + 2);
  for (int y = 0; y < h; ++y) {
    const float* a = ext.ptr<float>(y);
    const float* b = ext.ptr<float>(y + 1);
    const float* c = ext.ptr<float>(y + 2);
    for (int x = 0; x < hw + 2; ++x) t[x] = a[x] + b[x] + c[x];
    float* o = dst.ptr<float>(y);
    for (int x = 0; x < hw; ++x) o[x] = (t[x] + t[x + 1] + t[x + 2]) * (1.f / 9.f);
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
  cv::Mat power, logpow, background;
  std::vector<float> row;

  Padded(cv::Size size, double width, FftBackend fft_backend, FftPlanning fft_planning)
      : image(size), width_bins(width), backend(fft_backend), planning(fft_planning) {
    const double sx = size.width / (2 * kPi * width), sy = size.height / (2 * kPi * width);  // envelope, px
    // Zero padding keeps the far side of the image, which the circular
    // transform wraps round, out of the envelope's reach; since the
    // certainty is small near the borders, 3/4 of a sigma is enough (1.5
    // sigmas gain 0.1 dB on the test gratings).
    auto pad = [fft_backend](int need) {
      return fft_backend == FftBackend::fftw ? fast_size(need) : cv::getOptimalDFTSize(need);
    };
    transform = {pad(size.width + int(std::ceil(0.75 * sx))), pad(size.height + int(std::ceil(0.75 * sy)))};
    fft = std::make_unique<RealFft2d>(transform, fft_backend, fft_planning);
    cx = certainty(size.width);
    cy = certainty(size.height);
    nx = inverse_normaliser(cx, sx, transform.width);
    ny = inverse_normaliser(cy, sy, transform.height);
    const float unscale = float(1.0 / (double(transform.width) * transform.height));  // of the inverse DFT
    for (float& v : nx) v *= unscale;
  }

  // Reuse between frames (automatic mode): the peaks of the last search, the
  // spectrum at each when found, and how many frames used them.
  bool searched = false;
  int frames_on_peaks = 0;
  std::vector<SpectralPeak> kept;
  struct AtPeak {
    float mean = -1;
    bool off_centre = false;
  };
  std::vector<AtPeak> kept_at;
  // What depends on the peaks only: the band (1 - the notches, half layout)
  // and, with FFTW, the columns it touches and the band on them.
  std::vector<SpectralPeak> band_peaks;
  bool band_ready = false;
  cv::Mat band, column_band;
  std::unique_ptr<ColumnSubsetFft> columns;
  std::vector<int> column_of;  // column u -> row of columns->spectrum(), -1 if not there
  FftBackend backend;
  FftPlanning planning;

  // The image, mean removed, times its certainty, zero-padded into r.
  void window(const cv::Mat& grey8, cv::Mat& r, int rows) const {
    const float mean = float(cv::mean(grey8)[0]);
    for (int y = 0; y < rows; ++y) {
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
  }

  // Loads the image into the transform and takes it forward.
  void load(const cv::Mat& grey8) {
    window(grey8, fft->real(), transform.height);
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
    spectral_box3_mean(power, logpow, transform.width);
    cv::log(logpow, logpow);
    return find_peaks(logpow, transform, image, o, width_bins, background);
  }

  // The mean power over the 3x3 transform bins round a peak, and whether a
  // neighbour holds more than twice the centre's (the peak has moved by a
  // bin or so); `bin(k, l)` gives the half spectrum at 0 <= k <= W/2 (or
  // nullptr if it lacks it: mean -1).
  template <class Bin>
  AtPeak at_peak(const SpectralPeak& p, Bin bin) const {
    const int w = transform.width, h = transform.height;
    const int k0 = int(std::lround(p.u_bins * w / image.width)), l0 = int(std::lround(p.v_bins * h / image.height));
    float s = 0, centre = 0, most = 0;
    for (int dl = -1; dl <= 1; ++dl)
      for (int dk = -1; dk <= 1; ++dk) {
        int k = (((k0 + dk) % w) + w) % w, l = (((l0 + dl) % h) + h) % h;
        if (k > w / 2) k = w - k, l = (h - l) % h;  // the conjugate: the same power
        const cv::Vec2f* z = bin(k, l);
        if (!z) return {};
        const float pw = (*z)[0] * (*z)[0] + (*z)[1] * (*z)[1];
        s += pw;
        if (dk || dl)
          most = std::max(most, pw);
        else
          centre = pw;
      }
    return {s / 9.f, most > 2 * centre};
  }
  std::vector<AtPeak> at_kept_full() const {
    std::vector<AtPeak> out;
    const cv::Mat& half = fft->half();
    for (const SpectralPeak& p : kept)
      out.push_back(at_peak(p, [&](int k, int l) { return &half.at<cv::Vec2f>(l, k); }));
    return out;
  }
  // Is every kept peak still there? One that lost more than half its
  // strength (in dB), or 6 dB, or moved off its bin, means the noise changed.
  bool kept_still_there(const std::vector<AtPeak>& now) const {
    for (size_t i = 0; i < kept.size(); ++i) {
      const double allowed_db = std::min(6.0, 0.5 * kept[i].strength_db);
      if (!(now[i].mean >= kept_at[i].mean * std::pow(10.0, -allowed_db / 10.0))) return false;
      if (now[i].off_centre && !kept_at[i].off_centre) return false;
    }
    return true;
  }

  // A full search on the loaded transform; its peaks are kept for the next frames.
  std::vector<SpectralPeak> search_and_keep(const cv::Mat& grey8, const NotchOptions& o) {
    kept = spread_peaks(grey8, search(o.search), o.min_spread);
    kept_at = at_kept_full();
    searched = true;
    frames_on_peaks = 1;
    return kept;
  }

  void make_band(const std::vector<SpectralPeak>& peaks) {
    auto same = [&] {
      if (!band_ready || peaks.size() != band_peaks.size()) return false;
      for (size_t i = 0; i < peaks.size(); ++i)
        if (peaks[i].u_bins != band_peaks[i].u_bins || peaks[i].v_bins != band_peaks[i].v_bins) return false;
      return true;
    };
    if (same()) return;
    const int w = transform.width, h = transform.height;
    band.create(h, w / 2 + 1, CV_32F);
    band.setTo(1.f);  // the product of the notches, then 1 - it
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
            if (d2 < reach * reach) band.at<float>(((l % h) + h) % h, km) *= float(1.0 - std::exp(-d2 * inv2s2));
          }
        }
      }
    band = 1.f - band;  // the band-pass: what the notches take out
    band_peaks = peaks;
    band_ready = true;
    if (backend != FftBackend::fftw) return;
    // The columns the band touches, for frames that reuse these peaks.
    std::vector<int> us;
    for (int k = 0; k < band.cols; ++k)
      for (int l = 0; l < h; ++l)
        if (band.at<float>(l, k) != 0.f) {
          us.push_back(k);
          break;
        }
    if (!columns) columns = std::make_unique<ColumnSubsetFft>(transform, planning);
    columns->set_columns(us);
    column_of.assign(band.cols, -1);
    column_band.create(int(us.size()), h, CV_32F);
    for (size_t j = 0; j < us.size(); ++j) {
      column_of[us[j]] = int(j);
      for (int l = 0; l < h; ++l) column_band.at<float>(int(j), l) = band.at<float>(l, us[j]);
    }
  }

  // The image minus the estimate (noise: the inverse transform, unnormalised).
  cv::Mat subtract(const cv::Mat& grey8, const cv::Mat& noise) {
    cv::Mat out(image, CV_8U);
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

  // On the loaded transform.
  cv::Mat filter(const cv::Mat& grey8, const std::vector<SpectralPeak>& peaks) {
    make_band(peaks);
    cv::Mat& half = fft->half();
    for (int l = 0; l < half.rows; ++l) {
      cv::Vec2f* z = half.ptr<cv::Vec2f>(l);
      const float* g = band.ptr<float>(l);
      for (int k = 0; k < half.cols; ++k) z[k] *= g[k];
    }
    fft->inverse();
    return subtract(grey8, fft->real());
  }

  // A frame on the kept peaks: the transform on the band's columns only.
  // Empty if the kept peaks are gone (the caller searches again).
  cv::Mat filter_on_kept(const cv::Mat& grey8) {
    make_band(kept);
    if (!columns) {  // cv::dft: the full transform, no search
      load(grey8);
      return kept_still_there(at_kept_full()) ? filter(grey8, kept) : cv::Mat();
    }
    window(grey8, columns->real(), image.height);
    columns->forward(image.height);
    cv::Mat& spec = columns->spectrum();
    std::vector<AtPeak> now;
    for (const SpectralPeak& p : kept)
      now.push_back(at_peak(p, [&](int k, int l) -> const cv::Vec2f* {
        return column_of[k] < 0 ? nullptr : &spec.at<cv::Vec2f>(column_of[k], l);
      }));
    if (!kept_still_there(now)) return {};
    for (int j = 0; j < spec.rows; ++j) {
      cv::Vec2f* z = spec.ptr<cv::Vec2f>(j);
      const float* g = column_band.ptr<float>(j);
      for (int l = 0; l < spec.cols; ++l) z[l] *= g[l];
    }
    columns->inverse(image.height);
    return subtract(grey8, columns->real());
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
  if (options_.refresh_frames < 1) throw InputError("notch: refresh: must be at least 1");
  if (options_.mode == NotchMode::mask && (options_.mask.empty() || options_.mask.type() != CV_8UC1))
    throw InputError("notch: mask: expected an 8-bit grey mask image");
}
NotchFilter::~NotchFilter() = default;
NotchFilter::NotchFilter(NotchFilter&&) noexcept = default;
NotchFilter& NotchFilter::operator=(NotchFilter&&) noexcept = default;

NotchFilter::Padded& NotchFilter::padded_for(cv::Size size) {
  if (!padded_ || padded_->image != size)
    padded_ = std::make_unique<Padded>(size, options_.width_bins, backend_, planning_);
  return *padded_;
}

std::vector<SpectralPeak> NotchFilter::find(const cv::Mat& grey8) {
  check_input(grey8, options_);
  std::vector<SpectralPeak> peaks;
  if (options_.mode == NotchMode::listed) {
    for (const cv::Point2d& f : options_.at_bins) peaks.push_back(make_peak(f.x, f.y, grey8.size()));
  } else if (options_.mode == NotchMode::automatic) {
    Padded& p = padded_for(grey8.size());
    p.load(grey8);
    peaks = spread_peaks(grey8, p.search(options_.search), options_.min_spread);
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
  if (options_.mode == NotchMode::listed) {
    const std::vector<SpectralPeak> peaks = find(grey8);
    if (removed) *removed = peaks;
    if (peaks.empty()) return grey8.clone();
    Padded& p = padded_for(grey8.size());
    p.load(grey8);
    return p.filter(grey8, peaks);
  }
  Padded& p = padded_for(grey8.size());  // a new size starts afresh
  if (p.searched && p.frames_on_peaks < options_.refresh_frames) {
    ++p.frames_on_peaks;
    if (p.kept.empty()) {
      if (removed) removed->clear();
      return grey8.clone();
    }
    cv::Mat out = p.filter_on_kept(grey8);
    if (!out.empty()) {
      if (removed) *removed = p.kept;
      return out;
    }
  }
  p.load(grey8);
  const std::vector<SpectralPeak> peaks = p.search_and_keep(grey8, options_);
  if (removed) *removed = peaks;
  if (peaks.empty()) return grey8.clone();
  return p.filter(grey8, peaks);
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
