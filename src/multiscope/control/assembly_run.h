#pragma once
// The assembly task's run (assembly_task.h), shared by its two source files:
// the legs (assembly_task.cpp) and the jaws' tracking (assembly_run_jaws.cpp).
// Internal to the control module.
#include <chrono>
#include <cmath>
#include <future>
#include <string>
#include <vector>

#include "multiscope/control/assembly_task.h"

namespace multiscope::control::detail {

inline double wrap180(double a) { return std::remainder(a, 360.0); }
// The jaws' direction in the world for an angle (counter-clockwise on screen, y down).
inline cv::Point2d along(double deg) { return {std::cos(deg * CV_PI / 180), -std::sin(deg * CV_PI / 180)}; }
inline double wrap90(double a) { return std::remainder(a, 180.0); }

template <class T>
bool ready(std::future<T>& f) {
  return f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

class AssemblyRun {
 public:
  AssemblyRun(track::MultiViewTracker& tracker, const AssemblyTargets& targets, int high, AssemblyIO& io,
              const AssemblyOptions& opt)
      : tracker_(tracker), tg_(targets), high_(high), io_(io), opt_(opt) {}

  AssemblyResult run(const AssemblyGoal& goal);

 private:
  cv::Point2d stage_xy() const { return {io_.stage->position().x_um, io_.stage->position().y_um}; }
  double jaw_height_um() const {
    return io_.mount_z_origin_um + io_.manipulator->position().z_um + io_.stage->position().z_um;
  }
  void frame();
  void hint_lost_jaw();
  void choose_jaw_models(double jaw_z_um);  // the set taught nearest the jaws' height
  void drop_mismatched_jaw();
  template <class T>
  bool wait_for(std::future<T>& f, T& out);
  // World um, averaged over `frames` frames at rest (which also measure the wrist's offset).
  cv::Point2d measured_tip(int frames);
  double wrist_offset_deg() const { return offset_n_ ? offset_sum_deg_ / offset_n_ : 0.0; }
  bool correct_xy(const Waypoint& plate_wp, double tol_um, std::string& why);
  bool arm_to(const Waypoint& plate_wp, double tol_um, std::string& why);
  bool set_jaws(double width_um, stage::JawResult& out, std::string& why);
  bool move_arm(double dx, double dy, double z, std::string& why);
  bool leg(const PlanLeg& l, const AssemblyPlan& plan, const AssemblyGoal& goal, std::string& why);
  bool check(Precondition p, std::string& why);
  bool part_still_there(std::string& why);
  bool close_on_part(const PlanLeg& l, const AssemblyPlan& plan, std::string& why);
  bool measure_grip_depth(std::string& why);
  bool travel(const PlanLeg& l, const AssemblyGoal& goal, std::string& why);
  PartFootprint footprint(int target) const;
  bool centre_and_focus(std::string& why);
  void place_check(const AssemblyGoal& goal);
  bool placement_stands(const AssemblyGoal& goal, const AssemblyResult& before);
  void abort_safely(const AssemblyPlan& plan);
  void put_down(const AssemblyPlan& plan);
  bool report(const std::string& name, double started, bool ok, const std::string& why);
  bool pick_and_place(const AssemblyGoal& aim);

  track::MultiViewTracker& tracker_;
  const AssemblyTargets& tg_;
  int high_;
  AssemblyIO& io_;
  const AssemblyOptions& opt_;
  track::GripperPathEstimator path_;
  track::TrackFrame last_;
  track::GripperEstimate est_;
  double t_ = 0;
  int jaw_models_in_use_ = -1;  // the index in tg_.jaw_models the tracker searches the jaws with
  int part_id_ = 0;             // the tracker's target that follows the part (a new one if it had to be found again)
  double grip_depth_um_ = 0;    // the held part's centre behind the tips (measured at the grip)
  struct Fix {                  // the last frame that saw both jaws: what the arm's moves are counted from
    cv::Point2d tip_um;
    double angle_deg = 0, opening_um = 0;
    stage::StagePosition arm;
    double wrist_deg = 0;
    double jaw_width_um = 0;  // the manipulator's reading
    bool valid = false;
  } fix_;
  bool holding_at_goal_ = false;  // the legs that bring the held part onto the goal
  AssemblyGoal goal_;
  double measured_angle_deg_ = NAN;  // the jaws' world angle, as the last measured_tip() saw it
  double offset_sum_deg_ = 0;        // the jaws' measured angle less the wrist's reading, summed at rest
  int offset_n_ = 0;
  bool gripped_ = false, released_ = false, lifted_ = false, at_height_ = false;
  PartFootprint part_plate_;  // the part as planned, plate coordinates
  AssemblyResult res_;
};

}  // namespace multiscope::control::detail
