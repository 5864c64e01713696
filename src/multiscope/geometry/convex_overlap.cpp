#include "multiscope/geometry/convex_overlap.h"

#include <algorithm>

namespace multiscope::geometry {

bool convex_overlap(const std::vector<cv::Point2d>& a, const std::vector<cv::Point2d>& b) {
  for (const std::vector<cv::Point2d>* p : {&a, &b})
    for (size_t i = 0, n = p->size(); i < n; ++i) {
      const cv::Point2d e = (*p)[(i + 1) % n] - (*p)[i], nrm(-e.y, e.x);
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (const auto& q : a) amin = std::min(amin, nrm.dot(q)), amax = std::max(amax, nrm.dot(q));
      for (const auto& q : b) bmin = std::min(bmin, nrm.dot(q)), bmax = std::max(bmax, nrm.dot(q));
      const double tol = 1e-6 * cv::norm(nrm);
      if (amax <= bmin + tol || bmax <= amin + tol) return false;
    }
  return true;
}

}  // namespace multiscope::geometry
