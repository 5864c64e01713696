#pragma once
// The experiments' results as JSON, with the keys the CLI promises
// (docs/experiments.md lists them); NaN (not measured) becomes null.
#include <nlohmann/json.hpp>

#include "assembly_runs.h"
#include "focus_runs.h"
#include "recognition.h"
#include "servo_runs.h"
#include "table2.h"
#include "table3.h"

namespace multiscope::experiments {

nlohmann::json to_json(const Table2Result& r);
nlohmann::json to_json(const Table3Result& r);  // without the per-frame samples
nlohmann::json to_json(const RecognitionResult& r, bool with_trials = false);
nlohmann::json to_json(const ServoRunsResult& r, bool with_paths = false);
nlohmann::json to_json(const ServoRun& r, bool with_path = false);
nlohmann::json to_json(const FocusExperimentResult& r);
// The assembly's keys (issue's): runs, succeeded, placement_error_um, angle_error_deg, cycle_s {median, max},
// failures [{run, leg, why}]; with_runs adds every run's poses, legs and paths.
nlohmann::json to_json(const AssemblyRunsResult& r, bool with_runs = true);
nlohmann::json rig_json(const ExperimentRig& rig);

}  // namespace multiscope::experiments
