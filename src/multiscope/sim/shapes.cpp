#include "multiscope/sim/shapes.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "multiscope/sim/random.h"

namespace multiscope::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Radiances (grey levels before the camera's gain and offset): a dark epoxy
// top on a lighter bevelled rim, bright tinned leads, light laser marking;
// the plate's mean is 150.
constexpr float kLead = 215, kRim = 95, kTop = 45, kMarking = 165, kDimple = 70;
constexpr float kJaw = 70, kJawHighlight = 120;
constexpr float kPrint = 80;  // a site's printed line, darker than the plate's texture

Polygon rect(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

// Marking: two lines of glyphs, each a 3x5 grid of random cells (at least
// five on, so every glyph reads as a character), cells of one glyph merged
// into one polygon each by rows of adjacent cells.
void add_marking(double top_x0, double top_y0, double top_x1, double top_y1, Rng& rng, Layer& marking) {
  const double top_w = top_y1 - top_y0, top_l = top_x1 - top_x0;
  const double glyph_h = 0.26 * top_w, cell = glyph_h / 5, glyph_w = 3 * cell, gap = 1.2 * cell;
  const int per_line = std::max(1, int((0.62 * top_l + gap) / (glyph_w + gap)));
  const double line_l = per_line * glyph_w + (per_line - 1) * gap;
  const double line_gap = 0.5 * glyph_h;
  const double block_h = 2 * glyph_h + line_gap;
  const double x_start = 0.5 * (top_x0 + top_x1) - 0.5 * line_l;
  const double y_start = 0.5 * (top_y0 + top_y1) - 0.5 * block_h;
  for (int line = 0; line < 2; ++line)
    for (int g = 0; g < per_line; ++g) {
      uint16_t bits = 0;
      while (std::popcount(bits) < 5) bits = uint16_t(rng.next() & 0x7FFF);  // 15 cells
      const double gx = x_start + g * (glyph_w + gap), gy = y_start + line * (glyph_h + line_gap);
      for (int r = 0; r < 5; ++r)
        for (int c = 0; c < 3;) {
          if (!(bits >> (r * 3 + c) & 1)) {
            ++c;
            continue;
          }
          int e = c;
          while (e < 3 && (bits >> (r * 3 + e) & 1)) ++e;
          marking.polygons.push_back(rect(gx + c * cell, gy + r * cell, gx + e * cell, gy + (r + 1) * cell));
          c = e;
        }
    }
}

Polygon circle(cv::Point2d c, double r, int n) {
  Polygon p;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * (i + 0.5) / n;
    p.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a)});
  }
  return p;
}

}  // namespace

ObjectShape part_shape(const PartSpec& s) {
  Rng rng(stream_seed(s.seed, 0x7061727473ull));  // "parts"
  const double hl = s.length_um / 2, hw = s.width_um / 2;
  ObjectShape shape;
  shape.z_um = s.height_um;
  shape.size_um = {s.length_um, s.width_um};
  shape.silhouette.push_back(rect(-hl, -hw, hl, hw));
  // Surface 0 the top (rim, top, marking, dimple), 1 the leads.
  shape.surfaces.push_back({"top", s.height_um});

  // Leads along both long sides, centred, as many as the pitch allows; they
  // start under the body so no seam shows.
  Layer leads{kLead, {}, 1};
  if (s.lead_length_um > 0) {
    shape.surfaces.push_back({"leads", s.lead_height_fraction * s.height_um});
    const int n = std::max(1, int(std::floor((s.length_um - 2 * s.lead_width_um) / s.lead_pitch_um)) + 1);
    const double under = std::min(0.1 * s.width_um, 20.0);
    for (int i = 0; i < n; ++i) {
      const double xc = (i - (n - 1) / 2.0) * s.lead_pitch_um, x0 = xc - s.lead_width_um / 2,
                   x1 = xc + s.lead_width_um / 2;
      for (double side : {-1.0, 1.0}) {
        const double ya = side * (hw - under), yb = side * (hw + s.lead_length_um);
        leads.polygons.push_back(rect(x0, std::min(ya, yb), x1, std::max(ya, yb)));
        shape.silhouette.push_back(rect(x0, std::min(ya, yb), x1, std::max(ya, yb)));
      }
    }
    shape.layers.push_back(std::move(leads));
  }

  // The body: a lighter bevel rim around the flat top (the 3D edge seen from above).
  const float shade = float(rng.uniform() * 12.0 - 6.0);
  shape.layers.push_back({kRim + shade, {rect(-hl, -hw, hl, hw)}});
  const double bevel = std::min(0.07 * std::min(s.width_um, s.length_um), 40.0);
  shape.layers.push_back({kTop + shade, {rect(-hl + bevel, -hw + bevel, hl - bevel, hw - bevel)}});

  if (s.marking) {
    Layer marking{kMarking + shade, {}};
    add_marking(-hl + bevel, -hw + bevel, hl - bevel, hw - bevel, rng, marking);
    shape.layers.push_back(std::move(marking));
    // Pin-1 dimple near the first lead's corner: it makes the part's 180-degree turn visible.
    const double r = 0.07 * std::min(s.width_um, s.length_um);
    shape.layers.push_back({kDimple + shade, {circle({-hl + bevel + 2 * r, hw - bevel - 2 * r}, r, 24)}});
  }
  return shape;
}

ObjectShape gripper_shape(const Gripper& g) {
  // Tips at x = 0, jaws back to x = -jaw_length; each jaw's inner face is
  // straight (the opening is parallel), its outer face tapers to the tip.
  ObjectShape shape;
  shape.z_um = g.z_um;
  shape.surfaces.push_back({"jaws", 0.0});  // at the gripper's own z
  shape.size_um = {g.jaw_length_um, g.opening_um + 2 * g.jaw_width_um};
  const double o = g.opening_um / 2, L = g.jaw_length_um;
  Layer jaws{kJaw, {}}, highlight{kJawHighlight, {}};
  // Width of a jaw at x (tip at 0, base at -L).
  auto width_at = [&](double x) { return g.tip_width_um + (g.jaw_width_um - g.tip_width_um) * (-x / L); };
  for (double side : {-1.0, 1.0}) {
    auto at = [&](double x, double across) { return cv::Point2d(x, side * (o + across)); };
    const Polygon jaw = {at(-L, g.jaw_width_um), at(0, g.tip_width_um), at(0, 0), at(-L, 0)};
    jaws.polygons.push_back(jaw);
    shape.silhouette.push_back(jaw);
    // A specular strip along the jaw, between 35 % and 60 % of its width.
    const double xe = -0.08 * L;
    highlight.polygons.push_back({at(-L, 0.60 * width_at(-L)), at(xe, 0.60 * width_at(xe)), at(xe, 0.35 * width_at(xe)),
                                  at(-L, 0.35 * width_at(-L))});
  }
  shape.layers = {std::move(jaws), std::move(highlight)};
  return shape;
}

ObjectShape site_shape(const Site& t) {
  ObjectShape shape;
  shape.surfaces.push_back({"print", 0.0});
  shape.size_um = {t.length_um, t.width_um};
  const double hl = t.length_um / 2, hw = t.width_um / 2, w = t.line_um;
  Layer print{kPrint, {}};
  if (t.socket) {  // the inside is the footprint; the line lies outside it
    print.polygons = {rect(-hl - w, -hw - w, hl + w, -hw), rect(-hl - w, hw, hl + w, hw + w),
                      rect(-hl - w, -hw, -hl, hw), rect(hl, -hw, hl + w, hw)};
  } else {  // a cross: one bar along, two half-bars across (the layer's polygons are disjoint)
    print.polygons = {rect(-hl, -w / 2, hl, w / 2), rect(-w / 2, -hl, w / 2, -w / 2), rect(-w / 2, w / 2, w / 2, hl)};
  }
  shape.silhouette = print.polygons;
  shape.layers.push_back(std::move(print));
  return shape;
}

cv::Matx23d world_from_local(cv::Point2d p, double angle_deg) {
  const double a = angle_deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
  // cv::getRotationMatrix2D's matrix [c s; -s c] turns counter-clockwise on screen.
  return {c, s, p.x, -s, c, p.y};
}

cv::Matx23d compose(const cv::Matx23d& b, const cv::Matx23d& a) {
  return {b(0, 0) * a(0, 0) + b(0, 1) * a(1, 0),           b(0, 0) * a(0, 1) + b(0, 1) * a(1, 1),
          b(0, 0) * a(0, 2) + b(0, 1) * a(1, 2) + b(0, 2), b(1, 0) * a(0, 0) + b(1, 1) * a(1, 0),
          b(1, 0) * a(0, 1) + b(1, 1) * a(1, 1),           b(1, 0) * a(0, 2) + b(1, 1) * a(1, 2) + b(1, 2)};
}

cv::Point2d apply(const cv::Matx23d& m, cv::Point2d p) {
  return {m(0, 0) * p.x + m(0, 1) * p.y + m(0, 2), m(1, 0) * p.x + m(1, 1) * p.y + m(1, 2)};
}

}  // namespace multiscope::sim
