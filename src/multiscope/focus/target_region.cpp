#include "multiscope/focus/target_region.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"

namespace multiscope::focus {

std::vector<std::optional<Region>> target_regions(const std::vector<geometry::ViewGeometry>& views, cv::Point2d c,
                                                  double angle_deg, cv::Size2d size_um, double keep) {
  if (!(size_um.width > 0) || !(size_um.height > 0)) throw InputError("focus: the target's size must be positive");
  if (!(keep > 0) || keep > 1) throw InputError("focus: the share of the target kept must be in (0, 1]");
  const double a = angle_deg * CV_PI / 180, co = std::cos(a), si = std::sin(a);
  const double hl = 0.5 * keep * size_um.width, hw = 0.5 * keep * size_um.height;
  std::vector<std::optional<Region>> out;
  for (const geometry::ViewGeometry& v : views) {
    // Corners in world um (the turn of sim::world_from_local: [c s; -s c]), then pixels.
    std::vector<cv::Point> px;
    for (const cv::Point2d q :
         {cv::Point2d(-hl, -hw), cv::Point2d(hl, -hw), cv::Point2d(hl, hw), cv::Point2d(-hl, hw)}) {
      const cv::Point2d p = v.to_px(c + cv::Point2d(co * q.x + si * q.y, -si * q.x + co * q.y));
      px.emplace_back(int(std::lround(p.x)), int(std::lround(p.y)));
    }
    Region r;
    r.mask = cv::Mat::zeros(v.size_px, CV_8U);
    cv::fillConvexPoly(r.mask, px, cv::Scalar(255));
    // The ROI bounds the mask, so a measure scans only the target's pixels.
    r.roi = cv::boundingRect(px) & cv::Rect(0, 0, v.size_px.width, v.size_px.height);
    if (r.roi.empty() || cv::countNonZero(r.mask(r.roi)) == 0)
      out.emplace_back();
    else
      out.push_back(std::move(r));
  }
  return out;
}

int region_pixels(const Region& r) {
  if (!r.mask.empty()) return r.roi.empty() ? cv::countNonZero(r.mask) : cv::countNonZero(r.mask(r.roi));
  return r.roi.area();
}

}  // namespace multiscope::focus
