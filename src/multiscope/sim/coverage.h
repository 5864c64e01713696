#pragma once
// Exact area coverage of polygons on the pixel grid: what fraction of each
// pixel's square a polygon covers, not a count of supersamples. It is what
// makes sub-pixel ground truth mean something: an edge moved by 0.1 px moves
// the rendered grey mass by exactly that much. The method is the signed-area
// accumulation of font rasterisers (libart, font-rs): each edge adds, per
// row, the area it leaves to its right; a running sum along the row turns
// that into coverage. Cost: the edges' length plus one pass over the area.
#include <opencv2/core.hpp>
#include <vector>

namespace multiscope::sim {

class CoverageRaster {
 public:
  // Coverage of the pixels of `area` (image pixels; pixel (i, j) is the square
  // [i - 0.5, i + 0.5) x [j - 0.5, j + 0.5), centres at integers).
  void reset(cv::Rect area);
  // A closed polygon in image pixel coordinates, either orientation; the
  // parts outside the area are clipped. Polygons of one layer must not
  // overlap (their coverages add, saturating at 1).
  void add_polygon(const std::vector<cv::Point2d>& px);
  // Coverage in [0, 1] of every pixel of the area (CV_32F, area size); clears
  // the accumulator for the next layer.
  void resolve(cv::Mat& coverage32f);
  cv::Rect area() const { return area_; }

 private:
  void add_segment(double x0, double y0, double x1, double y1, double dir);
  void add_piece(float* row, double xa, double xb, double d);

  cv::Rect area_;
  std::vector<float> acc_;  // area_.height rows of area_.width + 1
};

}  // namespace multiscope::sim
