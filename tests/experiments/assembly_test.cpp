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
    std::cout << "[ figures  ] assembly " << r.rig << " run " << run.run << ": "
              << (run.task.succeeded ? "ok" : "FAILED") << " " << run.task.reason << ", truth " << run.truth_error_um
              << " um " << run.truth_angle_error_deg << " deg, vision " << run.task.placement_error_um << " um, "
              << run.task.time_s << " s; legs:";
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

// One run with a fault: the task must stop at the leg where it shows, saying why.
AssemblyRun faulty_run(const AssemblyFaults& f, const control::AssemblyOptions& task = {}) {
  AssemblyRunsOptions o;
  o.runs = 1;
  o.faults = f;
  o.task = task;
  const AssemblyRunsResult r = run_assembly(rig_named("paper"), o);
  print(r);
  return r.list.at(0);
}

bool saw(const AssemblyRun& run, const std::string& event) {
  for (const std::string& e : run.grip_events)
    if (e.rfind(event, 0) == 0) return true;
  return false;
}

TEST(AssemblyExperiment, AGripThatMissesIsToldAndTheTaskStops) {
  // Told the mount is 250 um lower than it is, the task closes the jaws 250 um above the grip height: over the top.
  AssemblyFaults f;
  f.mount_z_error_um = -250;
  const AssemblyRun run = faulty_run(f);
  EXPECT_FALSE(run.task.succeeded);
  EXPECT_EQ(run.task.failed_leg, "close");
  EXPECT_NE(run.task.reason.find("the grip missed"), std::string::npos) << run.task.reason;
  EXPECT_FALSE(saw(run, "grasped"));
}

TEST(AssemblyExperiment, JawsClosingOnTheLeadsAreTold) {
  // Told the mount is 150 um higher than it is, the jaws come down to 50 um: below the leads' top (100 um).
  AssemblyFaults f;
  f.mount_z_error_um = 150;
  const AssemblyRun run = faulty_run(f);
  EXPECT_FALSE(run.task.succeeded);
  EXPECT_EQ(run.task.failed_leg, "close");
  EXPECT_NE(run.task.reason.find("not on the part's 600"), std::string::npos) << run.task.reason;
}

TEST(AssemblyExperiment, JawsThatWouldComeDownOnThePartDoNotDescend) {
  // Planning for a 360 um wide outline, the jaws open to 560 um: they would come down on the 600 um body's
  // edges. Seen from above they cover its leads first, the part is lost from view, and the jaws stay up.
  AssemblyFaults f;
  f.told_outline_width_um = 360;
  const AssemblyRun run = faulty_run(f);
  EXPECT_FALSE(run.task.succeeded);
  EXPECT_EQ(run.task.failed_leg, "descend");
  EXPECT_NE(run.task.reason.find("the part is not tracked"), std::string::npos) << run.task.reason;
  EXPECT_FALSE(saw(run, "pushed"));
}

TEST(AssemblyExperiment, APartPushedOnTheWayDownIsNoticed) {
  AssemblyFaults f;
  f.nudge_um = 120;
  const AssemblyRun run = faulty_run(f);
  EXPECT_TRUE(saw(run, "pushed"));
  EXPECT_FALSE(run.task.succeeded);
  EXPECT_EQ(run.task.failed_leg, "descend");
  EXPECT_NE(run.task.reason.find("the part was pushed"), std::string::npos) << run.task.reason;
  EXPECT_FALSE(saw(run, "grasped"));
}

// The arm stops while it lowers the held part onto the goal: the task aborts, and puts the part down there
// (a clear place) instead of keeping it in the jaws.
TEST(AssemblyExperiment, AnAbortWithThePartInTheJawsPutsItDownOverTheGoal) {
  AssemblyFaults f;
  f.stop_arm_in_leg = "lower";
  const AssemblyRun run = faulty_run(f);
  EXPECT_FALSE(run.task.succeeded);
  EXPECT_EQ(run.task.failed_leg, "lower");
  EXPECT_NE(run.task.reason.find("injected fault: the arm stopped"), std::string::npos) << run.task.reason;
  EXPECT_NE(run.task.reason.find("the part was put down over the goal and let go"), std::string::npos)
      << run.task.reason;
  ASSERT_FALSE(run.task.legs.empty());
  EXPECT_EQ(run.task.legs.back().name, "put_down");
  EXPECT_TRUE(run.task.legs.back().ok) << run.task.legs.back().why;
  EXPECT_TRUE(saw(run, "grasped"));
  EXPECT_TRUE(saw(run, "released"));
  EXPECT_FALSE(saw(run, "hit_plate"));
  EXPECT_LE(run.truth_error_um, 50);  // on the plate, near the goal: within reach of a new task
}

// The arm stops while it lifts the part: put back where it was picked from.
TEST(AssemblyExperiment, AnAbortWhileLiftingPutsThePartBack) {
  AssemblyFaults f;
  f.stop_arm_in_leg = "lift";
  const AssemblyRun run = faulty_run(f);
  EXPECT_EQ(run.task.failed_leg, "lift");
  EXPECT_NE(run.task.reason.find("put down where it was picked from"), std::string::npos) << run.task.reason;
  EXPECT_TRUE(saw(run, "released"));
  EXPECT_LE(cv::norm(run.end_um - run.start_um), 50);
}

// A re-placement whose arm stops before the jaws close on the part: the part lies where the first placement
// put it, and that placement stands.
TEST(AssemblyExperiment, AReplacementThatFailsBeforeTheGripLeavesTheFirstPlacement) {
  control::AssemblyOptions task;
  task.replace_above_um = 0;  // every placement is picked and placed again once
  AssemblyFaults f;
  f.stop_arm_in_leg = "descend";
  f.stop_arm_at_start = 2;
  const AssemblyRun run = faulty_run(f, task);
  EXPECT_TRUE(run.task.succeeded) << run.task.reason;
  EXPECT_EQ(run.task.replacements, 1);
  EXPECT_TRUE(run.task.failed_leg.empty()) << run.task.failed_leg;
  EXPECT_NE(run.task.reason.find("re-placement: descend: the arm's move stopped"), std::string::npos)
      << run.task.reason;
  EXPECT_NE(run.task.reason.find("the placement before it stands"), std::string::npos) << run.task.reason;
  EXPECT_LE(run.truth_error_um, kPlacementGoalUm);
  EXPECT_LE(run.truth_angle_error_deg, kAngleGoalDeg);
  EXPECT_NEAR(run.task.placement_error_um, run.truth_error_um, 2.0);
}

}  // namespace
}  // namespace multiscope::experiments
