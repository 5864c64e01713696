// The vision node's live focus readout: each view's sharpness, and each
// tracked target's over its body (focus::target_regions) where it lies in a
// view, on the raw frames (the pipelines remove the detail a measure sees).
#include "multiscope/common/error.h"
#include "multiscope/focus/measures.h"
#include "multiscope/focus/target_region.h"
#include "multiscope/nodes/vision_node.h"

namespace multiscope::nodes {

namespace pb = net::pb;

namespace {
// 0 where the region has nothing to measure (a view down, a sliver at the edge).
double sharpness_or_zero(const cv::Mat& image, const focus::Region& region) {
  if (image.empty()) return 0;
  try {
    return focus::sharpness(image, focus::Measure::automatic, region);
  } catch (const InputError&) {
    return 0;
  }
}
}  // namespace

void VisionNode::add_sharpness(pb::VisionFrame& vf) {
  for (const camera::Frame& f : latest_.raw) vf.add_sharpness(sharpness_or_zero(f.image, {}));
  for (pb::TargetState& st : last_states_) {
    if (!st.tracked() || !(st.length_um() > 0) || !(st.width_um() > 0)) continue;
    const std::vector<std::optional<focus::Region>> regions =
        focus::target_regions(views_, {st.x_um(), st.y_um()}, st.angle_deg(), {st.length_um(), st.width_um()});
    for (size_t v = 0; v < regions.size() && v < latest_.raw.size() && int(v) < st.views_size(); ++v)
      if (regions[v]) st.mutable_views(int(v))->set_sharpness(sharpness_or_zero(latest_.raw[v].image, *regions[v]));
  }
}

}  // namespace multiscope::nodes
