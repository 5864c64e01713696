#include "multiscope/match/ncc_search.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "multiscope/common/error.h"
#include "multiscope/image/grey.h"
#include "multiscope/image/pyramid.h"
#include "multiscope/match/overlap.h"
#include "multiscope/match/pyramid_search.h"

namespace multiscope::match {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string rect_text(const cv::Rect& r) {
  std::ostringstream s;
  s << r.x << "," << r.y << "," << r.width << "," << r.height;
  return s.str();
}

void validate_options(const NccModel& model, const cv::Mat& image, const SearchOptions& opt) {
  if (model.width() > image.cols || model.height() > image.rows)
    throw InputError("model " + std::to_string(model.width()) + "x" + std::to_string(model.height()) +
                     " is larger than the image " + std::to_string(image.cols) + "x" + std::to_string(image.rows));
  if (!(opt.min_score >= 0.0 && opt.min_score <= 100.0)) throw InputError("min score: must be within 0..100");
  if (opt.max_results < 1) throw InputError("max results: must be at least 1");
  if (!(opt.max_overlap >= 0.0 && opt.max_overlap <= 1.0)) throw InputError("max overlap: must be within 0..1");
  validate(opt.angles, "search angles");
  if (!model.options().angles.covers(opt.angles))
    throw InputError("search angles: the model was made for " + std::to_string(model.options().angles.min_deg) + ":" +
                     std::to_string(model.options().angles.max_deg) + " degrees, which does not cover the request");
  validate(opt.scales, "search scales");
  if (!model.options().scales.covers(opt.scales))
    throw InputError("search scales: the model was made for " + to_string(model.options().scales) +
                     ", which does not cover " + to_string(opt.scales));
  if (opt.top_level < -1 || opt.top_level > model.top_level())
    throw InputError("top level: must be -1 (automatic) or 0.." + std::to_string(model.top_level()));
}

// Where the model centre may lie, in image pixels: the whole image, or the
// requested region, which must admit a placement.
cv::Rect checked_region(const NccModel& model, const cv::Mat& image, const SearchOptions& opt) {
  const cv::Rect all(0, 0, image.cols, image.rows);
  if (!opt.region) return all;
  const cv::Rect r = *opt.region;
  if (r.width <= 0 || r.height <= 0) throw InputError("region: width and height must be positive");
  const cv::Rect region = r & all;
  if (region.area() == 0) throw InputError("region " + rect_text(r) + ": lies outside the image");
  if (!region_admits_placement(model, image.size(), region, opt))
    throw InputError("region " + rect_text(r) + ": admits no placement of the " + std::to_string(model.width()) + "x" +
                     std::to_string(model.height()) + " model inside the " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + " image (its centre must lie in the region)");
  return region;
}

// The centre pixels where a w x h support box (offset in the model as given)
// lies inside an image of `size`, turned and scaled about the model centre,
// meet the region. Angle 0 at scale 1 is exact: integer placements, as
// eq. 3.4 is defined; other poses allow a pixel of slack (never refuse a
// placement the search could make).
bool placement_meets(const cv::Rect& support, double cx, double cy, cv::Size size, const cv::Rect& region,
                     double angle_deg, double scale) {
  double lo[2], hi[2];
  if (angle_deg == 0.0 && scale == 1.0) {
    lo[0] = std::floor(-support.x + cx + 0.5), hi[0] = std::floor(size.width - support.x - support.width + cx + 0.5);
    lo[1] = std::floor(-support.y + cy + 0.5), hi[1] = std::floor(size.height - support.y - support.height + cy + 0.5);
  } else {
    const double a = angle_deg * kPi / 180.0, c = scale * std::cos(a), s = scale * std::sin(a);
    double ext[4] = {1e300, -1e300, 1e300, -1e300};
    for (double u : {support.x - 0.5 - cx, support.x + support.width - 0.5 - cx})
      for (double v : {support.y - 0.5 - cy, support.y + support.height - 0.5 - cy}) {
        const double qx = c * u + s * v, qy = -s * u + c * v;
        ext[0] = std::min(ext[0], qx), ext[1] = std::max(ext[1], qx);
        ext[2] = std::min(ext[2], qy), ext[3] = std::max(ext[3], qy);
      }
    lo[0] = std::floor(-0.5 - ext[0]) - 1, hi[0] = std::ceil(size.width - 0.5 - ext[1]) + 1;
    lo[1] = std::floor(-0.5 - ext[2]) - 1, hi[1] = std::ceil(size.height - 0.5 - ext[3]) + 1;
  }
  return std::max(lo[0], double(region.x)) <= std::min(hi[0], double(region.x + region.width - 1)) &&
         std::max(lo[1], double(region.y)) <= std::min(hi[1], double(region.y + region.height - 1));
}

}  // namespace

bool region_admits_placement(const NccModel& model, cv::Size image_size, const cv::Rect& region_in,
                             const SearchOptions& opt) {
  const cv::Rect region = region_in & cv::Rect(cv::Point(0, 0), image_size);
  if (region.area() == 0) return false;
  const cv::Rect support = cv::boundingRect(model.mask());
  const double cx = (model.width() - 1) / 2.0, cy = (model.height() - 1) / 2.0;
  const double scale = opt.scales.min;  // the smallest box
  const AngleRange& a = opt.angles;
  if (placement_meets(support, cx, cy, image_size, region, a.min_deg, scale)) return true;
  if (a.min_deg == a.max_deg) return false;
  // Every degree of the range (and its end): the box's extents change slowly.
  const SearchWindow win{a, opt.scales};
  for (int d = int(std::floor(a.min_deg)) + 1; d < a.max_deg + 1; ++d) {
    const double angle = std::min(double(d), a.max_deg);
    if (win.angle_in(angle, 1e-9) && placement_meets(support, cx, cy, image_size, region, angle, scale)) return true;
  }
  return false;
}

std::vector<Match> find_matches(const NccModel& model, const cv::Mat& image_in, const SearchOptions& opt,
                                SearchStats* stats) {
  const cv::Mat image = image::to_grey8(image_in, "image");
  validate_options(model, image, opt);
  const cv::Rect region = checked_region(model, image, opt);
  const Frame frame = make_frame(model, image, opt, region);
  return suppress_overlaps(pyramid_search(model, frame, opt, stats), model.width(), model.height(), opt.max_overlap,
                           opt.max_results);
}

}  // namespace multiscope::match
