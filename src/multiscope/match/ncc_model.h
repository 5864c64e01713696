#pragma once
// The NCC model: made once from a grey image (and optional mask), searched
// many times. It holds the box pyramid of the model and, per level, the
// template variants rotated over the angle range it was made for.
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "multiscope/match/angle_range.h"
#include "multiscope/match/pose_refiner.h"
#include "multiscope/match/rotated_score.h"
#include "multiscope/match/scale_range.h"
#include "multiscope/match/template_variant.h"
#include "multiscope/match/variant_cache.h"

namespace multiscope::match {

struct ModelOptions {
  AngleRange angles;   // the angles the model will be searched over
  ScaleRange scales;   // the scales it will be searched over (1:1 = none)
  int max_level = -1;  // top pyramid level; -1 = automatic (coarsest with >= 64 model pixels, docs/match.md)
};

// One pyramid level of the model.
struct ModelLevel {
  int level = 0;
  cv::Mat values;  // CV_32F model at this level
  cv::Mat mask;    // CV_8U, 255 = model pixel
  double center_x = 0, center_y = 0;
  double angle_step_deg = 0;
  std::vector<double> angles_deg;  // the searched angles at this level
  bool wraps = false;              // angle neighbours wrap around (full circle)
  double scale_step = 0;           // between neighbouring scales, as a ratio's logarithm
  std::vector<double> scales;      // the searched scales at this level ({1} without scale search)
  // Level 0 of a wide range: its candidates go to the pose refiner from the
  // pose the coarser level predicts, and a rotation is made only where that
  // fails (402 rotations of a 128x128 model over 360 degrees would cost 56 MB).
  bool on_demand = false;
  // The top level's variants, all made with the model (index k + angles * j);
  // empty at the other levels, whose variants are made on first use.
  std::vector<TemplateVariant> variants;
  std::shared_ptr<const VariantCache> cache;

  int angle_count() const { return int(angles_deg.size()); }
  int scale_count() const { return int(scales.size()); }
  // Index of the searched angle nearest to a (degrees), and of the scale nearest to s.
  int nearest_angle(double a) const;
  int nearest_scale(double s) const;
  // Variant of angle k at scale j: the stored one at the top level, else made
  // on first use (kept while the model's cache budget lasts). With the scan
  // form (placement_scan's taps and runs) when `scan_form`.
  std::shared_ptr<const TemplateVariant> variant(int k, int j = 0, bool scan_form = false) const;
};

class NccModel {
 public:
  // image: any depth/colour image::to_grey8 accepts. mask: same size, non-zero
  // = model pixel (empty = all). Throws InputError on an empty, flat (zero
  // variance) or too small model, a mask of another size, or bad options.
  static NccModel create(const cv::Mat& image, const cv::Mat& mask = {}, const ModelOptions& options = {});

  // The versioned model file (docs/match.md): source image, mask and options;
  // the pyramid and variants are rebuilt on load, deterministically.
  std::string serialize() const;
  static NccModel deserialize(const std::string& bytes, const std::string& what = "model");
  void save(const std::string& path) const;
  static NccModel load(const std::string& path);
  // True when the bytes start like a model file (and not an image).
  static bool looks_like_model_file(const std::string& path);

  int width() const;
  int height() const;
  const cv::Mat& image() const;  // 8-bit grey source
  const cv::Mat& mask() const;   // 8-bit, 255 = model pixel
  const ModelOptions& options() const;
  int top_level() const;  // the automatic (or requested) top level
  // A coarser top level that a sharp-edged model's searches for matches of
  // r >= 0.5 start from (its few pixels kept their contrast); top_level()
  // when there is none. Weak matches need the finer top's ranking.
  int sharp_top_level() const;
  const ModelLevel& level(int l) const;
  const PoseRefiner& refiner() const;
  // Eq. 3.4 of the full-resolution model at any angle (the final score).
  const RotatedScorer& scorer() const;

 private:
  struct Data;
  std::shared_ptr<const Data> d_;
};

}  // namespace multiscope::match
