#pragma once
// The experiments' results as JSON, with the keys the CLI promises
// (docs/experiments.md lists them); NaN (not measured) becomes null.
#include <nlohmann/json.hpp>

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
nlohmann::json rig_json(const ExperimentRig& rig);

}  // namespace multiscope::experiments
