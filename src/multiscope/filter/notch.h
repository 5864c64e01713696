#pragma once
// Periodic noise (paper §3.1, Fig. 6): transform, multiply by a frequency
// mask, transform back. notch:auto and notch:at put smooth (Gaussian) notches
// at the periodic peaks and their conjugates; notch:mask multiplies by a mask
// image the user painted, as in the paper. docs/filter.md says why the
// automatic notches work on a zero-padded transform with normalised
// convolution (an image's borders are not periodic).
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/filter/fft.h"
#include "multiscope/filter/peaks.h"

namespace multiscope::filter {

enum class NotchMode { automatic, listed, mask };

struct NotchOptions {
  NotchMode mode = NotchMode::automatic;
  PeakSearchOptions search;          // automatic
  std::vector<cv::Point2d> at_bins;  // listed: (u, v) in image bins, either of each conjugate pair
  // automatic, listed: notch gain 1 - exp(-d^2 / (2 width^2)), d the distance
  // from the peak in image bins.
  double width_bins = 3.0;
  // automatic: the noise of a camera is fixed-pattern, so the peaks found on
  // one frame serve the next ones. A full search runs on the first frame (and
  // after a change of image size), then every refresh_frames-th frame, and on
  // any frame where the power at a kept peak has fallen by more than half its
  // strength in dB, or 6 dB (the grating changed: that frame is searched
  // afresh). On the frames between, only the band's columns are transformed.
  // A peak that appears is found within refresh_frames frames. 1 = search
  // every frame.
  int refresh_frames = 10;
  // automatic: with a bound (spread=, e.g. 0.6), a found peak is notched only
  // when its power lies over the whole frame as a camera's grating does
  // (peak_spread.h); an object's own periodic detail in focus (an IC's leads)
  // is confined to the object and stays. 0 (the default) notches every peak
  // found: fringes whose phase drifts over the frame (scikit-image's cell)
  // would not pass the phase-coherent check, though they are noise.
  double min_spread = 0;
  cv::Mat mask;  // mask: 8-bit, the image size, centred (DC at (W/2, H/2)), 0 = remove, 255 = keep
};

// Holds the FFT plans and buffers for the last image size: make one per
// camera (or thread) and reuse it.
class NotchFilter {
 public:
  explicit NotchFilter(NotchOptions options = {}, FftBackend backend = FftBackend::fftw,
                       FftPlanning planning = FftPlanning::measure);
  ~NotchFilter();
  NotchFilter(NotchFilter&&) noexcept;
  NotchFilter& operator=(NotchFilter&&) noexcept;

  // The filtered 8-bit image; `removed`, if given, gets the notched peaks
  // (none in mask mode). Automatic mode with no peak returns the input as is;
  // it reuses its peaks on later frames (NotchOptions::refresh_frames).
  // Throws InputError on an empty or non-8-bit image, one smaller than 16x16,
  // or a mask of another size.
  cv::Mat apply(const cv::Mat& grey8, std::vector<SpectralPeak>* removed = nullptr);

  // The peaks apply() would notch on a first frame (automatic: found, always
  // by a full search, leaving apply()'s kept peaks alone; listed: as given;
  // mask: none).
  std::vector<SpectralPeak> find(const cv::Mat& grey8);

  const NotchOptions& options() const { return options_; }
  FftBackend backend() const { return backend_; }

 private:
  struct Padded;
  struct Plain;
  Padded& padded_for(cv::Size size);
  NotchOptions options_;
  FftBackend backend_;
  FftPlanning planning_;
  std::unique_ptr<Padded> padded_;
  std::unique_ptr<Plain> plain_;
};

// The centred log-magnitude display (spectrum.h) of the periodic component of
// an image: the layout of notch:mask images.
cv::Mat spectrum_display(const cv::Mat& grey8, FftBackend backend = FftBackend::fftw);

// Draws a ring round each peak and its conjugate on a centred display.
void mark_peaks(cv::Mat& display, const std::vector<SpectralPeak>& peaks, double radius_px);

}  // namespace multiscope::filter
