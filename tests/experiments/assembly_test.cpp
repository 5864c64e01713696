// The assembly experiment at small size: picks and places on the simulator,
// scored against the truth.
#include <gtest/gtest.h>

#include <iostream>

#include "experiments/assembly_runs.h"

namespace multiscope::experiments {
namespace {

ExperimentRig rig_named(const std::string& name) {
  RigSetup s;
  s.rig = name;
  return make_rig(s);
}

void print(const AssemblyRunsResult& r) {
  std::cout << "[ figures  ] assembly " << r.rig << ": mount z " << r.mount_z_origin_um << " um\n";
  for (const AssemblyRun& run : r.list) {
    std::cout << "[ figures  ] assembly " << r.rig << " run " << run.run << ": " << (run.task.succeeded ? "ok" : "FAILED")
              << " " << run.task.reason << ", truth " << run.truth_error_um << " um " << run.truth_angle_error_deg
              << " deg, vision " << run.task.placement_error_um << " um, " << run.task.time_s << " s; legs:";
    for (const auto& l : run.task.legs) std::cout << " " << l.name << " " << l.time_s << (l.ok ? "" : " FAIL " + l.why);
    std::cout << "; grip:";
    for (const auto& e : run.grip_events) std::cout << " " << e;
    std::cout << "\n";
  }
}

void check_runs(const std::string& rig, int runs) {
  AssemblyRunsOptions o;
  o.runs = runs;
  const AssemblyRunsResult r = run_assembly(rig_named(rig), o);
  print(r);
  EXPECT_EQ(r.succeeded, o.runs);
  EXPECT_LE(r.placement_max_um, kPlacementGoalUm);
  EXPECT_LE(r.angle_max_deg, kAngleGoalDeg);
}

TEST(AssemblyExperiment, PicksAndPlacesOnThePaperRig) { check_runs("paper", 2); }

}  // namespace
}  // namespace multiscope::experiments
