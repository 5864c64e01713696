#pragma once
// Periodic peaks in a power spectrum: bins that stand far above the local
// background of the spectrum, away from the low frequencies. See
// docs/filter.md, "notch:auto".
#include <opencv2/core.hpp>
#include <vector>

namespace multiscope::filter {

// One periodic component. (u, v) in DFT bins of the image: cycles per image
// width and per image height, u >= 0 (the conjugate (-u, -v) is implied), v
// signed, positive down.
struct SpectralPeak {
  double u_bins = 0, v_bins = 0;
  double freq_cyc_per_px = 0;  // |(u/W, v/H)|
  double period_px = 0;        // 1 / freq
  double angle_deg = 0;        // wave vector, counter-clockwise on screen from +x, in [0, 180)
  double strength_db = 0;      // power above the local background (found peaks; 0 for listed ones)
};

// The search runs on the log of the power averaged over 3x3 bins (the caller
// smooths). A bin is a peak when it is the maximum of its 5x5 neighbourhood,
// lies at least min_freq_cyc_per_px from DC, its log power exceeds the local
// background (the mean log power over the 20x20 bins around it, taken as 5x5
// blocks of 4x4) by threshold_db, and exceeds the means along its own row and
// its own column (3 to 8 bins away on either side) by half that, so that the
// lines that straight edges draw through a spectrum are not peaks. The
// strongest max_peaks are kept; one within `merge_bins` of a stronger one is
// taken for its side lobe.
struct PeakSearchOptions {
  double threshold_db = 12.0;
  double min_freq_cyc_per_px = 0.02;
  int max_peaks = 24;
};

// The peak record of frequency (u, v) in bins of an image of `size` (a
// negative u is replaced by the conjugate).
SpectralPeak make_peak(double u_bins, double v_bins, cv::Size size);

// Searches a half spectrum of log power (CV_32F, rows x (cols/2 + 1), the
// layout of fft.h) of a transform of `transform_size` taken over an image of
// `image_size` (the transform may be zero-padded; peaks come out in image
// bins). `background` is a workspace.
std::vector<SpectralPeak> find_peaks(const cv::Mat& logpow, cv::Size transform_size, cv::Size image_size,
                                     const PeakSearchOptions& options, double merge_bins, cv::Mat& background);

}  // namespace multiscope::filter
