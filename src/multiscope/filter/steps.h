#pragma once
// The step parsers of the pipeline text: one per step name.
#include <string>

#include "multiscope/filter/notch.h"
#include "multiscope/filter/pipeline.h"

namespace multiscope::filter {

// Parses one step, "name" or "name:args"; `position` (1-based) goes into
// error messages. Throws InputError.
Step parse_step(const std::string& text, int position, FftPlanning planning = FftPlanning::measure);

// The notch step's arguments (what follows "notch:"), also used by the
// spectrum command; `where` names the step in errors.
NotchOptions parse_notch_args(const std::string& args, const std::string& where = "notch");

}  // namespace multiscope::filter
