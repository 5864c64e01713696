#pragma once
// A camera's pixels, named as GenICam's pixel format naming convention does
// (PFNC: "Mono8", "Mono16", "BayerRG8", ...), turned into the 8-bit grey the
// pipeline takes: Mono8 as it is, deeper mono formats scaled to 8 bits,
// Bayer mosaics demosaiced and RGB turned to grey.
#include <cstddef>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace multiscope::camera {

// The formats grey8_from_pixels converts.
const std::vector<std::string>& grey8_pixel_formats();
bool is_grey8_convertible(const std::string& pixel_format);

// The bytes one frame of `size_px` takes in `pixel_format` (0 when unsupported).
size_t frame_bytes(const std::string& pixel_format, cv::Size size_px);

// One frame as 8-bit grey (a copy: `data` stays the caller's). Mono10/12/14/16
// are little-endian 16-bit containers, shifted down to their top 8 bits.
// Rows are `padding_bytes` apart beyond their pixels (a GenICam buffer's
// x padding). InputError for an unsupported format; RuntimeFailure when
// `size_bytes` is smaller than the frame (the device sent a short frame).
cv::Mat grey8_from_pixels(const std::string& pixel_format, const void* data, size_t size_bytes, cv::Size size_px,
                          size_t padding_bytes = 0);

}  // namespace multiscope::camera
