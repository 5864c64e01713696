#include "multiscope/image/synthetic.h"

#include <opencv2/imgproc.hpp>

namespace multiscope::image {

cv::Mat random_texture(cv::Size size, uint64_t seed, double sigma_px, int lo, int hi) {
  cv::RNG rng(seed);
  cv::Mat noise(size, CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  cv::Mat blurred;
  if (sigma_px > 0)
    cv::GaussianBlur(noise, blurred, cv::Size(), sigma_px, sigma_px, cv::BORDER_REFLECT);
  else
    blurred = noise;
  cv::Mat out;
  cv::normalize(blurred, blurred, lo, hi, cv::NORM_MINMAX);
  blurred.convertTo(out, CV_8U);
  return out;
}

cv::Mat place(const cv::Mat& src, cv::Size dst_size, double sx, double sy, double dx, double dy, double angle_deg) {
  cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(float(sx), float(sy)), angle_deg, 1.0);
  m.at<double>(0, 2) += dx - sx;
  m.at<double>(1, 2) += dy - sy;
  cv::Mat out;
  cv::warpAffine(src, out, m, dst_size, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace multiscope::image
