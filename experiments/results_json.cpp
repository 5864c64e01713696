#include "results_json.h"

#include <cmath>

namespace multiscope::experiments {

namespace {
nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
nlohmann::json point(cv::Point2d p) { return nlohmann::json::array({p.x, p.y}); }
}  // namespace

nlohmann::json rig_json(const ExperimentRig& rig) {
  nlohmann::json views = nlohmann::json::array();
  for (size_t v = 0; v < rig.views.size(); ++v)
    views.push_back({{"name", rig.views[v].name},
                     {"zoom", rig.views[v].zoom},
                     {"um_per_px", rig.views[v].um_per_px()},
                     {"true_um_per_px", rig.true_views[v].um_per_px()}});
  return {{"name", rig.rig.name},
          {"simulator", rig.rig.simulator},
          {"calibrated", rig.calibrated},
          {"calibration_s", rig.calibration_s},
          {"seed", rig.seed},
          {"views", views}};
}

nlohmann::json to_json(const Table2Result& r) {
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : r.views)
    views.push_back({{"name", v.name},
                     {"zoom", v.zoom},
                     {"frames", v.frames},
                     {"distance_px", num(v.frames ? v.distance_px : NAN)},
                     {"distance_std_px", num(v.distance_std_px)},
                     {"true_distance_px", num(v.true_distance_px)},
                     {"ratio", num(v.frames ? v.ratio : NAN)},
                     {"expected_ratio", num(v.expected_ratio)},
                     {"ratio_error_pct", num(v.ratio_error_pct)},
                     {"true_ratio", num(v.true_ratio)},
                     {"paper_distance_px", v.paper_distance_px},
                     {"paper_ratio", v.paper_ratio}});
  return {{"rig", r.rig},
          {"calibrated", r.calibrated},
          {"true_distance_um", r.true_distance_um},
          {"distance_um", r.measured_distance_um},
          {"views", views}};
}

nlohmann::json to_json(const Table3Result& r) {
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : r.views)
    views.push_back({{"name", v.name},
                     {"zoom", v.zoom},
                     {"moving_distance_px", num(v.moving_distance_px > 0 ? v.moving_distance_px : NAN)},
                     {"peak_to_peak_px", num(v.peak_to_peak_px)},
                     {"ratio", num(v.ratio > 0 ? v.ratio : NAN)},
                     {"expected_ratio", num(v.expected_ratio)},
                     {"ratio_error_pct", num(v.ratio_error_pct)},
                     {"fit_rms_px", num(v.fit_rms_px)},
                     {"true_moving_distance_px", num(v.true_moving_distance_px)},
                     {"frames", v.frames},
                     {"lost_frames", v.lost_frames},
                     {"paper_moving_distance_px", v.paper_moving_distance_px}});
  return {{"rig", r.rig},
          {"calibrated", r.calibrated},
          {"frames", r.frames},
          {"max_error_um", num(r.max_error_um)},
          {"views", views}};
}

nlohmann::json to_json(const RecognitionResult& r, bool with_trials) {
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : r.views)
    views.push_back({{"name", v.name},
                     {"zoom", v.zoom},
                     {"trials", v.trials},
                     {"recognised", v.recognised},
                     {"rate_pct", v.rate_pct},
                     {"worst_angle_deg", v.worst_angle_deg},
                     {"max_position_error_px", v.max_position_error_px},
                     {"max_angle_error_deg", v.max_angle_error_deg},
                     {"min_score", v.min_score},
                     {"mean_search_ms", v.mean_search_ms}});
  nlohmann::json j = {{"rig", r.rig}, {"angles", r.angles}, {"views", views}};
  if (with_trials) {
    nlohmann::json t = nlohmann::json::array();
    for (const auto& x : r.trials) {
      nlohmann::json pe = nlohmann::json::array(), ae = nlohmann::json::array();
      for (double e : x.position_error_px) pe.push_back(num(e));
      for (double e : x.angle_error_deg) ae.push_back(num(e));
      t.push_back({{"angle_deg", x.angle_deg},
                   {"random", x.random},
                   {"recognised", x.recognised},
                   {"score", x.score},
                   {"position_error_px", pe},
                   {"angle_error_deg", ae}});
    }
    j["trials"] = t;
  }
  return j;
}

nlohmann::json to_json(const ServoRun& r, bool with_path) {
  nlohmann::json j = {{"start_um", point(r.start_um)},
                      {"angle_deg", r.angle_deg},
                      {"succeeded", r.succeeded},
                      {"time_s", r.time_s},
                      {"frames", r.frames},
                      {"residual_px", r.residual_px},
                      {"residual_um", r.residual_um},
                      {"true_residual_px", r.true_residual_px},
                      {"true_residual_um", r.true_residual_um}};
  if (!r.succeeded) j["reason"] = r.reason;
  if (with_path) {
    nlohmann::json p = nlohmann::json::array();
    for (const auto& q : r.path_um) p.push_back(point(q));
    j["path_um"] = p;
  }
  return j;
}

nlohmann::json to_json(const ServoRunsResult& r, bool with_paths) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& x : r.list) list.push_back(to_json(x, with_paths));
  return {{"rig", r.rig},
          {"runs", r.runs},
          {"succeeded", r.succeeded},
          {"median_time_s", r.median_time_s},
          {"max_time_s", r.max_time_s},
          {"max_residual_px", r.max_residual_px},
          {"max_residual_um", r.max_residual_um},
          {"max_true_residual_px", r.max_true_residual_px},
          {"max_true_residual_um", r.max_true_residual_um},
          {"start_region_um",
           {r.start_region_um.x, r.start_region_um.y, r.start_region_um.width, r.start_region_um.height}},
          {"list", list}};
}

namespace {
// A view of Table 2 in focus beside the same at z = 0.
nlohmann::json table2_focus_json(const FocusExperimentResult& r) {
  nlohmann::json views = nlohmann::json::array();
  for (size_t v = 0; v < r.table2_in_focus.views.size(); ++v) {
    const Table2View& f = r.table2_in_focus.views[v];
    const Table2View& z = r.table2_at_zero.views.at(v);
    views.push_back({{"name", f.name},
                     {"frames", f.frames},
                     {"distance_px", num(f.frames ? f.distance_px : NAN)},
                     {"ratio", num(f.frames ? f.ratio : NAN)},
                     {"expected_ratio", num(f.expected_ratio)},
                     {"ratio_error_pct", num(f.ratio_error_pct)},
                     {"ratio_error_pct_at_z0", num(z.ratio_error_pct)}});
  }
  const double high = r.table2_in_focus.views.empty() ? NAN : r.table2_in_focus.views.back().ratio_error_pct;
  const double high0 = r.table2_at_zero.views.empty() ? NAN : r.table2_at_zero.views.back().ratio_error_pct;
  return {{"stage_z_um", r.table2_z_um},
          {"high_ratio_error_pct", num(high)},
          {"high_ratio_error_pct_at_z0", num(high0)},
          {"distance_um", r.table2_in_focus.measured_distance_um},
          {"true_distance_um", r.table2_in_focus.true_distance_um},
          {"views", views}};
}
}  // namespace

nlohmann::json to_json(const FocusExperimentResult& r) {
  nlohmann::json list = nlohmann::json::array();
  for (const FocusRunResult& x : r.runs) {
    nlohmann::json j = {{"start_z_um", x.start_z_um}, {"succeeded", x.succeeded}, {"z_um", x.z_um},
                        {"error_um", x.error_um},     {"frames", x.frames},       {"time_s", x.time_s}};
    if (!x.succeeded) j["reason"] = x.reason;
    list.push_back(j);
  }
  nlohmann::json heights = nlohmann::json::array();
  for (const FocusHeight& h : r.heights)
    heights.push_back({{"surface", h.surface},
                       {"view", h.view},
                       {"measured_um", num(h.measured_um)},
                       {"truth_um", h.truth_um},
                       {"error_um", num(h.error_um)},
                       {"map_median_um", num(h.map_median_um)}});
  nlohmann::json j = {{"rig", r.rig},
                      {"autofocus",
                       {{"runs", int(r.runs.size())},
                        {"succeeded", r.succeeded},
                        {"truth_z_um", r.truth_z_um},
                        {"max_error_um", r.max_error_um},
                        {"median_error_um", num(r.median_error_um)},
                        {"median_frames", r.median_frames},
                        {"max_frames", r.max_frames},
                        {"median_time_s", r.median_time_s},
                        {"max_time_s", r.max_time_s},
                        {"list", list}}},
                      {"heights", heights},
                      {"sweep",
                       {{"z_um", r.sweep_z_um},
                        {"time_s", r.sweep_time_s},
                        {"valid_fraction", r.valid_fraction},
                        {"single_frame_z_um", r.single_frame_z_um}}}};
  if (r.table2_run) j["table2_in_focus"] = table2_focus_json(r);
  return j;
}

namespace {
nlohmann::json path_json(const std::vector<cv::Point3d>& path) {
  nlohmann::json out = nlohmann::json::array();
  for (const cv::Point3d& p : path) out.push_back({p.x, p.y, p.z});
  return out;
}

nlohmann::json assembly_run_json(const AssemblyRun& x) {
  nlohmann::json legs = nlohmann::json::array();
  for (const auto& l : x.task.legs) legs.push_back({{"name", l.name}, {"time_s", l.time_s}, {"ok", l.ok}});
  return {{"run", x.run},
          {"start_um", {x.start_um.x, x.start_um.y}},
          {"start_angle_deg", x.start_angle_deg},
          {"goal_um", {x.goal.center_um.x, x.goal.center_um.y}},
          {"goal_angle_deg", x.goal.angle_deg},
          {"succeeded", x.task.succeeded},
          {"placement_error_um", num(x.task.placement_error_um)},
          {"angle_error_deg", num(x.task.angle_error_deg)},
          {"truth_error_um", num(x.truth_error_um)},
          {"truth_angle_error_deg", num(x.truth_angle_error_deg)},
          {"time_s", x.task.time_s},
          {"replacements", x.task.replacements},
          {"legs", legs},
          {"grip_events", x.grip_events},
          {"planned_path", path_json(x.task.planned_path)},
          {"executed_path", path_json(x.task.executed_path)}};
}
}  // namespace

nlohmann::json to_json(const AssemblyRunsResult& r, bool with_runs) {
  nlohmann::json failures = nlohmann::json::array(), runs = nlohmann::json::array();
  for (const AssemblyRun& x : r.list) {
    if (!x.task.succeeded)
      failures.push_back({{"run", x.run}, {"leg", x.task.failed_leg}, {"why", x.task.reason}});
    else if (x.truth_error_um > kPlacementGoalUm || x.truth_angle_error_deg > kAngleGoalDeg)
      failures.push_back({{"run", x.run}, {"leg", "verify"}, {"why", "placed outside the goal (truth)"}});
    if (with_runs) runs.push_back(assembly_run_json(x));
  }
  nlohmann::json j = {
      {"rig", r.rig},
      {"runs", r.runs},
      {"succeeded", r.succeeded},
      {"placement_error_um", {{"median", num(r.placement_median_um)}, {"max", num(r.placement_max_um)}}},
      {"angle_error_deg", {{"median", num(r.angle_median_deg)}, {"max", num(r.angle_max_deg)}}},
      {"cycle_s", {{"median", num(r.cycle_median_s)}, {"max", num(r.cycle_max_s)}}},
      {"mount_z_origin_um", r.mount_z_origin_um},
      {"failures", failures}};
  if (with_runs) j["list"] = runs;
  return j;
}

}  // namespace multiscope::experiments
