#include "multiscope/match/overlap.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "multiscope/match/ncc_search.h"

namespace multiscope::match {

double box_overlap(double x1, double y1, double a1_deg, double x2, double y2, double a2_deg, double w, double h) {
  if (std::hypot(x1 - x2, y1 - y2) > std::hypot(w, h)) return 0.0;
  // cv::RotatedRect turns clockwise on screen; our angles turn counter-clockwise.
  const cv::RotatedRect r1(cv::Point2f(float(x1), float(y1)), cv::Size2f(float(w), float(h)), float(-a1_deg));
  const cv::RotatedRect r2(cv::Point2f(float(x2), float(y2)), cv::Size2f(float(w), float(h)), float(-a2_deg));
  std::vector<cv::Point2f> poly;
  const int kind = cv::rotatedRectangleIntersection(r1, r2, poly);
  if (kind == cv::INTERSECT_NONE || poly.size() < 3) return 0.0;
  std::vector<cv::Point2f> hull;
  cv::convexHull(poly, hull);
  return std::clamp(cv::contourArea(hull) / (w * h), 0.0, 1.0);
}

std::vector<Match> suppress_overlaps(std::vector<Match> matches, double w, double h, double max_overlap,
                                     int max_results) {
  std::stable_sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) { return a.score > b.score; });
  std::vector<Match> kept;
  for (const Match& m : matches) {
    if (int(kept.size()) >= max_results) break;
    bool clash = false;
    for (const Match& k : kept)
      if (box_overlap(m.x, m.y, m.angle_deg, k.x, k.y, k.angle_deg, w, h) > max_overlap) {
        clash = true;
        break;
      }
    if (!clash) kept.push_back(m);
  }
  return kept;
}

}  // namespace multiscope::match
