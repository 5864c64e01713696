#pragma once
// The last stage of a search: a candidate at full resolution gets its
// continuous pose (the pose refiner, or the discrete climb where that does not
// converge), kept inside the region and the search's ranges, and its exact r
// (eq. 3.4 for the model turned and scaled to that pose).
#include <opencv2/core.hpp>
#include <optional>

#include "multiscope/match/level_search.h"
#include "multiscope/match/ncc_search.h"

namespace multiscope::match {

class FinalPose {
 public:
  // top: the search's top level; work: the searched part of the image
  // (level 0); region: where centres may lie, in work's coordinates.
  FinalPose(const NccModel& model, int top, const cv::Mat& work, const LevelSearch& ls0, const SearchWindow& win,
            cv::Rect region, bool subpixel);

  // The match of a level-0 candidate (in work's coordinates), before the
  // minimum score is applied; nothing when it cannot be scored. A predicted
  // candidate whose refinement does not converge is climbed discretely with
  // the model turned to its pose, unless `fallback` is false (it is then
  // scored where it was predicted). A candidate whose refinement stays under
  // `give_up_r` (PoseRefiner's test, over its pixels) gets nothing: it cannot
  // beat what the search has found.
  std::optional<Match> finish(const Candidate& c, bool fallback = true, double give_up_r = -2) const;

 private:
  // The refined pose; nothing when it was given up.
  std::optional<Pose> refine(const Candidate& c, bool fallback, double give_up_r) const;
  // Nothing when it does not converge; `gave_up` set when under give_up_r.
  std::optional<Pose> refine_from(const Pose& start, double max_shift_px, const Pose& cell, bool keep_cell,
                                  double give_up_r, bool& gave_up) const;
  std::optional<double> exact_r(const Pose& p) const;

  const NccModel& model_;
  const cv::Mat& work_;
  const LevelSearch& ls0_;
  const SearchWindow& win_;
  cv::Rect region_;
  bool subpixel_;
  bool single_angle_, single_scale_;
  double frac_x_, frac_y_;
  double max_turn_deg_, max_log_scale_;
  const TemplateVariant* exact0_ = nullptr;
  std::shared_ptr<const TemplateVariant> exact0_holder_;
};

}  // namespace multiscope::match
