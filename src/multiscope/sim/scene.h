#pragma once
// What lies under the microscope, in stage micrometres: parts on the stage
// plate (they move with the stage), a micro gripper (fixed to the
// manipulator, so it does not move with the stage) and the plate's texture.
//
// Frames: a part's pose is in PLATE coordinates; at stage position s it is at
// world = plate + s. The gripper's pose is in WORLD coordinates. Angles are
// degrees counter-clockwise on screen (y down), as cv::getRotationMatrix2D.
// Heights: world z points up, towards the objectives, 0 where the plate is
// with the stage's z at 0; the stage's +z lowers the plate, so a surface h um
// above the plate is at world z = h - stage z (docs/sim.md).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace multiscope::sim {

// A procedural IC like the paper's: a body (a bevelled rim around a dark top),
// leads along both long sides, a marking (seeded glyphs) and a pin-1 dimple.
// At angle 0 the length runs along the x axis. The part's centre is the centre
// of its body; width x length is the body, the leads stick out beyond it.
struct PartSpec {
  std::string name = "IC";
  double width_um = 600;
  double length_um = 1200;
  double height_um = 300;  // top face above the part's base (the plate, unless lifted)
  // The leads' upper surface, as a share of height_um: gull-wing leads leave
  // the body part-way up and bend down to the plate (100 um on the default IC).
  double lead_height_fraction = 1.0 / 3;
  double lead_length_um = 80;  // beyond the body, on each long side
  double lead_width_um = 60;
  double lead_pitch_um = 150;  // leads per side = as many as fit the length
  bool marking = true;         // glyphs and pin-1 dimple (false: a symmetric part)
  uint64_t seed = 1;           // marking pattern and body shade
};

struct PlacedPart {
  PartSpec spec;
  double x_um = 0, y_um = 0;  // plate coordinates of the body centre
  double angle_deg = 0;
  double z_um = 0;  // the part's base above the plate (0: lying on it; > 0: lifted)
};

// Two parallel jaws. (x_um, y_um) is the midpoint between the jaw tips, in
// world coordinates; at angle 0 the jaws point along +x (the arm comes from
// the -x side). The inner faces are opening_um apart.
struct Gripper {
  double x_um = 0, y_um = 0;
  double angle_deg = 0;
  double opening_um = 700;
  double jaw_length_um = 1800;  // visible length of each jaw, back from its tip
  double jaw_width_um = 220;    // at the base; the outer edge tapers to tip_width_um
  double tip_width_um = 90;
  // World height of the jaws (above the plate while the stage's z is 0): the
  // gripper hangs from the manipulator, so the stage's z does not move it.
  double z_um = 150;
};

// A target site printed on the plate (it moves with the stage): a socket's
// outline, a thin dark frame whose inside is the footprint the part fills
// (length x width, leads included), or a marked spot, a cross length_um
// long. Parts are placed on it at (x_um, y_um, angle_deg), plate coordinates.
struct Site {
  std::string name = "S1";
  double x_um = 0, y_um = 0;
  double angle_deg = 0;
  double length_um = 1300, width_um = 800;  // the default IC with its leads, and 20 um to spare each side
  double line_um = 30;                      // the printed line's width
  bool socket = true;                       // false: a marked spot
};

// The stage plate: a band-limited random texture with detail at every zoom
// (octaves of 4, 16 and 64 um features), of lower contrast than the parts.
struct Plate {
  double grey = 150;          // mean radiance, grey levels
  double contrast_grey = 16;  // standard deviation of the texture; 0 = flat plate
  // Stage positions with |x|, |y| up to this render from a per-camera cache
  // built at construction; beyond it the plate is rendered directly (slower).
  double cached_travel_um = 2600;
};

struct Scene {
  std::vector<PlacedPart> parts;
  std::optional<Gripper> gripper;
  std::vector<Site> sites;  // printed on the plate, under the parts
  Plate plate;
  uint64_t seed = 1;  // plate texture and sensor noise
};

// The default scene: one default IC at the plate origin, no gripper.
Scene default_scene(uint64_t seed = 1);
// Throws InputError naming the object and the bad value (non-positive or non-finite sizes, ...).
void validate(const Scene& scene);

}  // namespace multiscope::sim
