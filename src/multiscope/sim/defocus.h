#pragma once
// The defocus blur of one surface: a Gaussian point spread of sigma pixels.
// Below 1.5 px the sampled Gaussian (what cv::GaussianBlur uses) is a poor
// blur: at sigma 0.3 px its side taps weigh 0.4 %, so a surface 30 um out of
// focus in a 250 um depth of field would render the same as one in focus and
// a focus curve would be flat around its peak. There the kernel is the
// discrete Gaussian (Lindeberg: e^-t I_n(t), t = sigma^2), whose variance is
// exactly sigma^2 at every size; above it, the sampled Gaussian, which has
// the same variance to within 1e-6 and is what cv::GaussianBlur does.
#include <opencv2/core.hpp>
#include <vector>

namespace multiscope::sim {

// Blur below this sigma is invisible in 8-bit frames; it is skipped.
constexpr double kMinDefocusSigmaPx = 0.05;

// The kernel's taps, -radius .. radius, summing to 1 (radius >= 1).
std::vector<float> defocus_kernel(double sigma_px);
// Half the kernel's width: how far the blur reaches, in pixels (0 below kMinDefocusSigmaPx).
int defocus_radius_px(double sigma_px);
// Blurs a CV_32F image in place (border: cv::BorderTypes); nothing below kMinDefocusSigmaPx.
void defocus_blur(cv::Mat& image32f, double sigma_px, int border);

}  // namespace multiscope::sim
