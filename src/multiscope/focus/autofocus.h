#pragma once
// Autofocus on the stage's z, coarse to fine (docs/focus.md):
//
//   1. coarse, in the low zoom, whose deep depth of field sees the target's
//      focus curve over the whole search range: three samples a coarse step
//      apart around the start, stepped on outwards until the best has a
//      lower one on each side, and a Gaussian through the best three;
//   2. fine, in the high zoom, whose shallow depth of field makes a narrow
//      peak: the same around the coarse estimate with a fine step;
//   3. final: two samples a final step either side of the fine estimate, and
//      a least-squares Gaussian (a parabola in log sharpness) through the high
//      zoom's samples near the peak; the stage goes there and takes one more
//      frame, which the result reports.
//
// Every capture scores every view, so the coarse frames also count in the
// fine fit where they are near the peak; a z already sampled is not taken
// again. Samples stay within the search range and the stage's z travel, and
// moves within its speed limit. One frame = one capture of all cameras.
#include <optional>
#include <string>
#include <vector>

#include "multiscope/focus/focus_io.h"

namespace multiscope::focus {

struct AutofocusOptions {
  // Tenengrad, not `auto`: within one search the exposure does not change,
  // and Tenengrad falls monotonically to its noise floor on either side of
  // the peak, where a contrast-normalised measure rises again (docs/focus.md).
  Measure measure = Measure::tenengrad;
  int coarse_view = 0;    // the lowest zoom
  int fine_view = -1;     // -1: the last camera (the highest zoom)
  double range_um = 600;  // samples stay within start +- range (and the z travel)
  double coarse_step_um = 400;
  double fine_step_um = 60;
  double final_step_um = 25;
  int max_frames = 20;  // captures, the last one at the result
  ZMoveOptions move;
};

struct FocusSample {
  double z_um = 0;
  std::vector<double> sharpness;  // per view (NaN where the target has no region)
};

struct AutofocusResult {
  bool succeeded = false;
  std::string reason;  // why not
  double z_um = 0;     // where the stage was left (the focus when succeeded)
  double start_z_um = 0;
  int frames = 0;
  double time_s = 0;                          // on io.wait's clock: moves, settling, exposures
  double coarse_z_um = NAN, fine_z_um = NAN;  // the passes' estimates
  double sharpness = NAN;                     // the fine view's, at z_um
  std::vector<FocusSample> samples;           // in the order taken (the last at z_um)
};

// Focuses the target whose region in each view is `regions` (target_regions;
// an empty optional: not seen there). InputError for bad options or a target
// the coarse or fine view does not see; a failure to find a peak is a result
// with succeeded = false and the stage back at its start.
AutofocusResult autofocus(FocusIO& io, const std::vector<std::optional<Region>>& regions,
                          const AutofocusOptions& options = {});

}  // namespace multiscope::focus
