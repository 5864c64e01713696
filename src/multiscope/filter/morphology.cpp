#include "multiscope/filter/morphology.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::filter {

namespace {
void check(const cv::Mat& m, const char* step) {
  if (m.empty() || m.type() != CV_8UC1) throw InputError(std::string(step) + ": expected a non-empty 8-bit grey image");
}

cv::Mat kernel(const StructuringElement& e, const char* step) {
  const cv::Size s = e.size_px;
  if (s.width < 1 || s.height < 1 || s.width % 2 == 0 || s.height % 2 == 0)
    throw InputError(std::string(step) + ": size: must be odd and positive, got " + std::to_string(s.width) + "x" +
                     std::to_string(s.height));
  const int shape = e.shape == ElementShape::rect    ? cv::MORPH_RECT
                    : e.shape == ElementShape::cross ? cv::MORPH_CROSS
                                                     : cv::MORPH_ELLIPSE;
  return cv::getStructuringElement(shape, s);
}

cv::Mat morph(const cv::Mat& in, int op, const StructuringElement& e, const char* step) {
  check(in, step);
  cv::Mat out;
  cv::morphologyEx(in, out, op, kernel(e, step));
  return out;
}

cv::Mat binary(const cv::Mat& in) {
  cv::Mat b;
  cv::threshold(in, b, 127, 255, cv::THRESH_BINARY);
  return b;
}
}  // namespace

cv::Mat erode(const cv::Mat& m, const StructuringElement& e) { return morph(m, cv::MORPH_ERODE, e, "erode"); }
cv::Mat dilate(const cv::Mat& m, const StructuringElement& e) { return morph(m, cv::MORPH_DILATE, e, "dilate"); }
cv::Mat open(const cv::Mat& m, const StructuringElement& e) { return morph(m, cv::MORPH_OPEN, e, "open"); }
cv::Mat close(const cv::Mat& m, const StructuringElement& e) { return morph(m, cv::MORPH_CLOSE, e, "close"); }

cv::Mat thin(const cv::Mat& grey8, ThinningMethod method) {
  check(grey8, "thin");
  cv::Mat out;
  cv::ximgproc::thinning(
      binary(grey8), out,
      method == ThinningMethod::zhang_suen ? cv::ximgproc::THINNING_ZHANGSUEN : cv::ximgproc::THINNING_GUOHALL);
  return out;
}

cv::Mat thicken(const cv::Mat& grey8, int passes) {
  check(grey8, "thicken");
  if (passes < 0) throw InputError("thicken: passes: must be >= 0");
  // Thinning elements (Gonzalez & Woods): 1 foreground, -1 background, 0 any;
  // the other six are their rotations by 90 degrees.
  const int base[2][9] = {{-1, -1, -1, 0, 1, 0, 1, 1, 1}, {0, -1, -1, 1, 1, -1, 1, 1, 0}};
  std::vector<cv::Mat> elements;
  for (const auto& b : base) {
    cv::Mat k(3, 3, CV_32S);
    for (int i = 0; i < 9; ++i) k.at<int>(i / 3, i % 3) = b[i];
    for (int r = 0; r < 4; ++r) {
      elements.push_back(k.clone());
      cv::rotate(k, k, cv::ROTATE_90_CLOCKWISE);
    }
  }
  // Beyond the image is background: a frame of it, or hit-or-miss would
  // read the outside as both foreground and background.
  cv::Mat fg = binary(grey8), background;
  cv::copyMakeBorder(fg, fg, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::bitwise_not(fg, background);
  const cv::Rect inside(1, 1, grey8.cols, grey8.rows);
  cv::Mat hit;
  for (int p = 0; p < passes; ++p)
    for (const cv::Mat& k : elements) {
      cv::morphologyEx(background, hit, cv::MORPH_HITMISS, k);
      hit(cv::Rect(0, 0, hit.cols, 1)).setTo(0), hit(cv::Rect(0, hit.rows - 1, hit.cols, 1)).setTo(0);
      hit(cv::Rect(0, 0, 1, hit.rows)).setTo(0), hit(cv::Rect(hit.cols - 1, 0, 1, hit.rows)).setTo(0);
      background.setTo(0, hit);  // thin the background (never the frame)
    }
  cv::Mat out;
  cv::bitwise_not(background(inside), out);
  return out;
}

}  // namespace multiscope::filter
