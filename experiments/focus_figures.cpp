#include "focus_figures.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::experiments {

namespace {
const cv::Scalar kWhite(255, 255, 255), kNoHeight(40, 40, 40);

void label(cv::Mat& img, const std::string& text, cv::Point at, double scale = 0.5) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, kWhite, 1, cv::LINE_AA);
}

std::string um(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f um", v);
  return b;
}
}  // namespace

cv::Mat height_map_picture(const focus::DepthMap& map, double lo_um, double hi_um, const std::string& title) {
  const cv::Mat& h = map.height_um;
  cv::Mat scaled(h.size(), CV_8U), valid = h == h;  // NaN is not equal to itself
  h.convertTo(scaled, CV_8U, 255.0 / (hi_um - lo_um), -255.0 * lo_um / (hi_um - lo_um));
  cv::Mat colour;
  cv::applyColorMap(scaled, colour, cv::COLORMAP_VIRIDIS);
  colour.setTo(kNoHeight, ~valid);
  // The picture: title above, the map, the scale bar at the right.
  const int bar_w = 24, margin = 90, top = 28;
  cv::Mat out(h.rows + top + 10, h.cols + margin + bar_w, CV_8UC3, cv::Scalar(0, 0, 0));
  colour.copyTo(out(cv::Rect(0, top, h.cols, h.rows)));
  label(out, title, {6, 19});
  cv::Mat ramp(h.rows, 1, CV_8U);
  for (int y = 0; y < h.rows; ++y) ramp.at<uint8_t>(y) = uint8_t(std::lround(255.0 * (h.rows - 1 - y) / (h.rows - 1)));
  cv::Mat ramp_colour;
  cv::applyColorMap(ramp, ramp_colour, cv::COLORMAP_VIRIDIS);
  cv::resize(ramp_colour, ramp_colour, {bar_w, h.rows}, 0, 0, cv::INTER_NEAREST);
  const int bx = h.cols + 12;
  ramp_colour.copyTo(out(cv::Rect(bx, top, bar_w, h.rows)));
  for (int i = 0; i <= 4; ++i) {
    const int y = top + int(std::lround((h.rows - 1) * (1.0 - i / 4.0)));
    cv::line(out, {bx + bar_w, y}, {bx + bar_w + 5, y}, kWhite);
    label(out, um(lo_um + (hi_um - lo_um) * i / 4.0), {bx + bar_w + 8, y + 5}, 0.4);
  }
  return out;
}

cv::Mat all_in_focus_picture(const cv::Mat& all_in_focus, const cv::Mat& frame, const std::string& frame_label) {
  const int top = 28, gap = 8;
  cv::Mat out(all_in_focus.rows + top, all_in_focus.cols + gap + frame.cols, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat a, b;
  cv::cvtColor(all_in_focus, a, cv::COLOR_GRAY2BGR);
  cv::cvtColor(frame, b, cv::COLOR_GRAY2BGR);
  a.copyTo(out(cv::Rect(0, top, a.cols, a.rows)));
  b.copyTo(out(cv::Rect(a.cols + gap, top, b.cols, b.rows)));
  label(out, "all in focus", {6, 19});
  label(out, frame_label, {a.cols + gap + 6, 19});
  return out;
}

void write_png(const std::string& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw InputError("--out: cannot write " + path);
}

}  // namespace multiscope::experiments
