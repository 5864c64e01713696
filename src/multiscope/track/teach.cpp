#include "multiscope/track/teach.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/match/ncc_model.h"

namespace multiscope::track {

TargetModel teach_target(const std::string& name, const std::vector<cv::Mat>& frames,
                         const std::vector<geometry::ViewGeometry>& views, const cv::RotatedRect& region_um,
                         cv::Size2d size_um, int min_side_px, const std::vector<cv::RotatedRect>& exclude_um,
                         match::ScaleRange scales) {
  if (frames.size() != views.size())
    throw InputError("teach " + name + ": " + std::to_string(frames.size()) + " frames for " +
                     std::to_string(views.size()) + " views");
  match::validate(scales, "teach " + name + ": scales");
  TargetModel t;
  t.name = name;
  t.size_um = size_um;
  t.per_view.resize(views.size());
  t.center_offset_px.assign(views.size(), {0, 0});
  t.angle0_deg = -region_um.angle;  // RotatedRect turns clockwise on screen
  cv::Point2f corners[4];
  region_um.points(corners);
  for (size_t v = 0; v < views.size(); ++v) {
    // The bounding box of the region's corners in this view, in whole pixels.
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const cv::Point2f& c : corners) {
      const cv::Point2d p = views[v].to_px(c);
      x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    const cv::Rect box(int(std::floor(x0 + 0.5)), int(std::floor(y0 + 0.5)),
                       int(std::floor(x1 + 0.5)) - int(std::floor(x0 + 0.5)) + 1,
                       int(std::floor(y1 + 0.5)) - int(std::floor(y0 + 0.5)) + 1);
    if (box.width < min_side_px || box.height < min_side_px) continue;
    if ((box & cv::Rect(0, 0, frames[v].cols, frames[v].rows)) != box) continue;
    match::ModelOptions mo;
    mo.angles = {-180, 180};
    mo.scales = scales;
    const cv::Point2d centre = views[v].to_px(region_um.center);
    t.center_offset_px[v] = centre - cv::Point2d(box.x + (box.width - 1) / 2.0, box.y + (box.height - 1) / 2.0);
    // Only the region counts: the mask is the region's outline in this view,
    // so what lies around the object (the plate, a neighbour) is not part of
    // the model and a moved or other instance still scores high.
    cv::Mat mask(box.size(), CV_8UC1, cv::Scalar(0));
    std::vector<cv::Point> poly;
    for (const cv::Point2f& c : corners) {
      const cv::Point2d p = views[v].to_px(c) - cv::Point2d(box.x, box.y);
      poly.emplace_back(int(std::lround(p.x * 16)), int(std::lround(p.y * 16)));
    }
    cv::fillConvexPoly(mask, poly, cv::Scalar(255), cv::LINE_8, 4);
    for (const cv::RotatedRect& ex : exclude_um) {
      cv::Point2f ec[4];
      ex.points(ec);
      std::vector<cv::Point> hole;
      for (const cv::Point2f& c : ec) {
        const cv::Point2d p = views[v].to_px(c) - cv::Point2d(box.x, box.y);
        hole.emplace_back(int(std::lround(p.x * 16)), int(std::lround(p.y * 16)));
      }
      cv::fillConvexPoly(mask, hole, cv::Scalar(0), cv::LINE_8, 4);
    }
    try {
      t.per_view[v] = match::NccModel::create(frames[v](box).clone(), mask, mo);
    } catch (const InputError&) {
      continue;  // a flat cut: this view cannot recognise the target
    }
  }
  for (const auto& m : t.per_view)
    if (m) return t;
  throw InputError("teach " + name + ": the region fits no view");
}

}  // namespace multiscope::track
