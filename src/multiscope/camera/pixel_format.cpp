#include "multiscope/camera/pixel_format.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::camera {

namespace {

struct Format {
  const char* name;
  int bytes_per_pixel;
  int significant_bits;  // mono: bits of the value; 8 for the others
  int cv_code;           // cvtColor code for Bayer and RGB, -1 for mono
};

// OpenCV names a Bayer pattern by the second row's second and third pixels,
// GenICam by the first row's first two: GenICam's RG is OpenCV's BG.
const Format kFormats[] = {
    {"Mono8", 1, 8, -1},
    {"Mono10", 2, 10, -1},
    {"Mono12", 2, 12, -1},
    {"Mono14", 2, 14, -1},
    {"Mono16", 2, 16, -1},
    {"BayerRG8", 1, 8, cv::COLOR_BayerBG2GRAY},
    {"BayerGR8", 1, 8, cv::COLOR_BayerGB2GRAY},
    {"BayerGB8", 1, 8, cv::COLOR_BayerGR2GRAY},
    {"BayerBG8", 1, 8, cv::COLOR_BayerRG2GRAY},
    {"RGB8", 3, 8, cv::COLOR_RGB2GRAY},
    {"BGR8", 3, 8, cv::COLOR_BGR2GRAY},
};

const Format* find_format(const std::string& name) {
  for (const Format& f : kFormats)
    if (name == f.name) return &f;
  return nullptr;
}

std::string format_list() {
  std::string s;
  for (const Format& f : kFormats) s += (s.empty() ? "" : ", ") + std::string(f.name);
  return s;
}

// Little-endian 16-bit values down to their top 8 significant bits
// (truncating: each grey level covers the same number of input values).
cv::Mat shift_to_8(const uint8_t* p, cv::Size size, size_t stride, int significant_bits) {
  cv::Mat out(size, CV_8UC1);
  const int shift = significant_bits - 8;
  for (int y = 0; y < size.height; ++y) {
    uint8_t* row = out.ptr<uint8_t>(y);
    const uint8_t* in = p + size_t(y) * stride;
    for (int x = 0; x < size.width; ++x) {
      const unsigned v = unsigned(in[2 * x]) | unsigned(in[2 * x + 1]) << 8;
      row[x] = uint8_t(std::min(255u, v >> shift));
    }
  }
  return out;
}

}  // namespace

const std::vector<std::string>& grey8_pixel_formats() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const Format& f : kFormats) v.emplace_back(f.name);
    return v;
  }();
  return names;
}

bool is_grey8_convertible(const std::string& pixel_format) { return find_format(pixel_format) != nullptr; }

size_t frame_bytes(const std::string& pixel_format, cv::Size size_px) {
  const Format* f = find_format(pixel_format);
  if (!f || size_px.width <= 0 || size_px.height <= 0) return 0;
  return size_t(size_px.width) * size_t(size_px.height) * size_t(f->bytes_per_pixel);
}

cv::Mat grey8_from_pixels(const std::string& pixel_format, const void* data, size_t size_bytes, cv::Size size_px,
                          size_t padding_bytes) {
  const Format* f = find_format(pixel_format);
  if (!f) throw InputError("pixel format " + pixel_format + ": not supported (supported: " + format_list() + ")");
  if (size_px.width <= 0 || size_px.height <= 0)
    throw RuntimeFailure("pixel format " + pixel_format + ": the frame has no size (" + std::to_string(size_px.width) +
                         "x" + std::to_string(size_px.height) + ")");
  const size_t stride = size_t(size_px.width) * size_t(f->bytes_per_pixel) + padding_bytes;
  const size_t need = stride * size_t(size_px.height) - padding_bytes;
  if (!data || size_bytes < need)
    throw RuntimeFailure("a " + std::to_string(size_px.width) + "x" + std::to_string(size_px.height) + " " +
                         pixel_format + " frame needs " + std::to_string(need) + " bytes, the device sent " +
                         std::to_string(size_bytes));
  const auto* p = static_cast<const uint8_t*>(data);
  if (f->bytes_per_pixel == 2) return shift_to_8(p, size_px, stride, f->significant_bits);
  // The camera's buffer goes back to its stream: wrap it only to copy or convert it.
  const cv::Mat in(size_px, f->bytes_per_pixel == 3 ? CV_8UC3 : CV_8UC1, const_cast<uint8_t*>(p), stride);
  if (f->cv_code < 0) return in.clone();
  cv::Mat out;
  cv::cvtColor(in, out, f->cv_code);
  return out;
}

}  // namespace multiscope::camera
