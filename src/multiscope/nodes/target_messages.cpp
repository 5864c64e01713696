#include "multiscope/nodes/target_messages.h"

namespace multiscope::nodes {

namespace pb = net::pb;

pb::TargetState to_message(const track::TargetState& s, int id) {
  pb::TargetState m;
  m.set_id(id);
  m.set_name(s.name);
  m.set_tracked(s.tracked);
  m.set_lost_frames(s.lost_frames);
  m.set_x_um(s.um.x);
  m.set_y_um(s.um.y);
  m.set_vx_um_s(s.velocity_um_s.x);
  m.set_vy_um_s(s.velocity_um_s.y);
  m.set_angle_deg(s.angle_deg);
  m.set_length_um(s.size_um.width);
  m.set_width_um(s.size_um.height);
  for (size_t v = 0; v < s.views.size(); ++v) {
    const track::ViewObservation& o = s.views[v];
    pb::ViewObservation* w = m.add_views();
    w->set_expected(o.expected);
    w->set_found(o.found);
    w->set_used(o.used);
    w->set_x_px(o.px.x);
    w->set_y_px(o.px.y);
    w->set_angle_deg(o.angle_deg);
    w->set_score(o.score);
    if (v < s.px.size()) w->set_fused_x_px(s.px[v].x), w->set_fused_y_px(s.px[v].y);
  }
  return m;
}

pb::TargetDistance to_message(const track::TargetDistance& d) {
  pb::TargetDistance m;
  m.set_a(d.a);
  m.set_b(d.b);
  m.set_um(d.um);
  for (double px : d.px) m.add_px(px);
  return m;
}

}  // namespace multiscope::nodes
