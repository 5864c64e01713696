#pragma once
// The focus tests' world: the realistic rig's cameras rendering a scene
// where a SimulatedStage is, the stage's clock advanced by the search's
// waits; and the truth of where a surface is in focus.
#include <memory>
#include <string>

#include "multiscope/focus/focus_io.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/sim_camera.h"
#include "multiscope/stage/simulated_stage.h"

namespace multiscope::focus::testing {

struct FocusRig {
  rig::RigConfig rig = rig::rig_preset("realistic");
  sim::SceneFn scene;
  stage::SimulatedStage stage;
  camera::CameraSet cameras;
  FocusIO io;

  // z_min_um: the stage's z travel from here (the rig's starts at 0, the
  // plate's focus; a search from below it needs room there).
  FocusRig(sim::MicroscopeSimulator sim, double start_z_um, double z_min_um = 0, uint64_t first_frame = 1)
      : FocusRig([sim] { return sim; }, start_z_um, travel(z_min_um), first_frame) {}
  // A scene that changes (asked for every frame), a travel of one's own.
  FocusRig(sim::SceneFn s, double start_z_um, stage::StageTravel t, uint64_t first_frame = 1)
      : scene(std::move(s)),
        stage(t, {}, {0, 0, start_z_um}),
        cameras(rig::open_rig_cameras(rig, sim::camera_sources(
                                               scene, [this] { return stage.position(); }, first_frame))) {
    io.cameras = &cameras;
    io.stage = &stage;
    io.wait = [this](double dt) { stage.advance(dt); };
  }

  // The realistic rig's travel with z from z_min_um.
  static stage::StageTravel travel(double z_min_um) {
    stage::StageTravel t = rig::rig_preset("realistic").stage;
    t.z_min_um = z_min_um;
    return t;
  }
};

// The stage z at which `surface` of object `object` is in focus in view v.
inline double in_focus_z_um(const sim::MicroscopeSimulator& s, int object, const std::string& surface, int v) {
  const sim::FrameTruth t = s.truth({0, 0});
  for (const sim::SurfaceTruth& f : t.objects.at(size_t(object)).surfaces)
    if (f.name == surface) return f.z_um + t.stage_z_um - t.focus_z_um.at(size_t(v));
  return NAN;
}

}  // namespace multiscope::focus::testing
