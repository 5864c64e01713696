#pragma once
// Conversion of any image OpenCV reads to the 8-bit grey the library works on.
#include <opencv2/core.hpp>
#include <string>

namespace multiscope::image {

// The rule: 8-bit grey is kept as is; 16-bit is scaled by 255/65535 (full range
// to full range, rounded); colour (BGR or BGRA) is converted with the ITU-R
// BT.601 luma weights of cv::cvtColor; float images are read as grey levels
// 0..255 and saturated. Anything else (empty, 2 channels, signed 8-bit) throws
// InputError naming `what`.
cv::Mat to_grey8(const cv::Mat& src, const std::string& what = "image");

// Reads an image file as 8-bit grey with the rule above. Throws InputError that
// tells a missing file from one OpenCV cannot decode.
cv::Mat read_grey8(const std::string& path);

}  // namespace multiscope::image
