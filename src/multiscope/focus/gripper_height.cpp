#include "multiscope/focus/gripper_height.h"

#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::focus {

FocusIO arm_focus_io(const FocusIO& io, stage::Stage& arm) {
  check(io);
  FocusIO out;
  out.stage = &arm;
  out.wait = io.wait;
  out.names.clear();
  for (int c = 0; c < camera_count(io); ++c) out.names.push_back(camera_name(io, c));
  FocusIO source = io;
  out.capture = [source]() mutable {
    camera::CameraCapture c = capture(source);
    for (camera::Frame& f : c.raw) f.stage_um.reset();
    return c;
  };
  return out;
}

GripperHeight gripper_height_from_focus(FocusIO& arm_io, const std::vector<std::optional<Region>>& jaw_regions,
                                        double plate_focus_stage_z_um, const AutofocusOptions& options) {
  if (!std::isfinite(plate_focus_stage_z_um)) throw InputError("gripper height: the plate's focus z is not a number");
  GripperHeight h;
  h.focus = autofocus(arm_io, jaw_regions, options);
  h.succeeded = h.focus.succeeded;
  h.reason = h.focus.reason;
  if (h.succeeded) h.z_origin_um = -plate_focus_stage_z_um - h.focus.z_um;
  return h;
}

}  // namespace multiscope::focus
