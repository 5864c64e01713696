#pragma once
// Spectrum helpers for the notch filter and its display.
//
// An image is not periodic: its DFT sees jumps where the right edge meets the
// left and the bottom the top, which put a bright cross through the spectrum
// and spread every non-integer frequency far along it. The periodic + smooth
// decomposition (L. Moisan, "Periodic plus smooth image decomposition", JMIV
// 2011) splits u = p + s, s smooth, p periodic without those jumps; filtering p
// and adding s back avoids both the cross and most of the leakage.
#include <opencv2/core.hpp>

namespace multiscope::filter {

// The half spectrum (fft.h layout) of the smooth component s of a CV_32F
// image, in closed form from the image's four borders: no extra 2-D FFT.
void smooth_component_half(const cv::Mat& image32f, cv::Mat& s_half);

// Signed frequency of half-spectrum row v (cycles per image height).
inline int signed_v(int row, int height) { return row <= height / 2 ? row : row - height; }

// The centred log-magnitude of a half spectrum as an 8-bit image of the full
// image size: pixel (W/2 + u, H/2 + v) shows ln(1 + |F(u, v)|), DC at
// (W/2, H/2), v down; scaled so that the darkest bin is 0 and the brightest
// apart from DC is 255.
cv::Mat centred_log_magnitude(const cv::Mat& half, cv::Size size);

}  // namespace multiscope::filter
