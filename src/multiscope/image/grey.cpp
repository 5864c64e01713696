#include "multiscope/image/grey.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::image {

cv::Mat to_grey8(const cv::Mat& src, const std::string& what) {
  if (src.empty()) throw InputError(what + ": empty image");
  const int ch = src.channels();
  if (ch != 1 && ch != 3 && ch != 4) throw InputError(what + ": unsupported channel count " + std::to_string(ch));
  cv::Mat grey;
  if (ch == 1) {
    grey = src;
  } else {
    cv::cvtColor(src, grey, ch == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  }
  switch (grey.depth()) {
    case CV_8U:
      return grey;  // shares the caller's pixels: the library never writes to its input
    case CV_16U: {
      cv::Mat out;
      grey.convertTo(out, CV_8U, 255.0 / 65535.0);
      return out;
    }
    case CV_32F:
    case CV_64F: {
      cv::Mat out;
      grey.convertTo(out, CV_8U);
      return out;
    }
    default:
      throw InputError(what + ": unsupported pixel type (use 8- or 16-bit unsigned, or float)");
  }
}

cv::Mat read_grey8(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a directory, not an image");
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": cannot decode image (" + e.err + ")");
  }
  if (img.empty()) throw InputError(path + ": cannot decode image (corrupt or unknown format)");
  return to_grey8(img, path);
}

}  // namespace multiscope::image
