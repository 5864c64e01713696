#include "multiscope/filter/rank.h"

#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::filter {

cv::Mat rank_filter(const cv::Mat& grey8, int size_px, double percent) {
  if (grey8.empty() || grey8.type() != CV_8UC1) throw InputError("rank: expected a non-empty 8-bit grey image");
  if (size_px < 1 || size_px % 2 == 0) throw InputError("rank: size: must be odd and positive");
  if (!(percent >= 0 && percent <= 100)) throw InputError("rank: p: must be in [0, 100]");
  const int n = size_px * size_px;
  const int want = int(std::lround(percent / 100.0 * (n - 1)));  // 0-based rank
  cv::Mat out;
  const cv::Mat square = cv::getStructuringElement(cv::MORPH_RECT, {size_px, size_px});
  if (want == 0) {
    cv::erode(grey8, out, square);  // the window's minimum: same as replicating the border
    return out;
  }
  if (want == n - 1) {
    cv::dilate(grey8, out, square);
    return out;
  }
  if (2 * want == n - 1) {
    cv::medianBlur(grey8, out, size_px);
    return out;
  }
  // Huang's sliding histogram along each row, the rank tracked incrementally.
  const int r = size_px / 2;
  cv::Mat pad;
  cv::copyMakeBorder(grey8, pad, r, r, r, r, cv::BORDER_REPLICATE);
  out.create(grey8.size(), CV_8U);
  for (int y = 0; y < grey8.rows; ++y) {
    std::array<int, 256> hist{};
    for (int dy = 0; dy < size_px; ++dy)
      for (int dx = 0; dx < size_px; ++dx) ++hist[pad.at<uchar>(y + dy, dx)];
    int m = 0, below = 0;  // below = number of values < m
    uchar* o = out.ptr<uchar>(y);
    for (int x = 0;; ++x) {
      while (below > want) below -= hist[--m];
      while (below + hist[m] <= want) below += hist[m++];
      o[x] = uchar(m);
      if (x + 1 == grey8.cols) break;
      for (int dy = 0; dy < size_px; ++dy) {
        const int gone = pad.at<uchar>(y + dy, x), come = pad.at<uchar>(y + dy, x + size_px);
        --hist[gone];
        if (gone < m) --below;
        ++hist[come];
        if (come < m) ++below;
      }
    }
  }
  return out;
}

}  // namespace multiscope::filter
