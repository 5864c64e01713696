#pragma once
// The black and white references inside a camera's pipeline text
// (docs/filter.md): reading them, and writing new ones into the text while
// keeping every other step as it is.
#include <optional>
#include <string>

#include "multiscope/filter/levels.h"

namespace multiscope::web {

// The first `levels:black=B,white=W` step's references (white=0 means 255);
// nullopt when the pipeline has no fixed levels step (none, or `levels:auto`).
std::optional<filter::Levels> levels_in_pipeline(const std::string& pipeline);
// The pipeline with its first levels step replaced by `levels` (or, when it has
// none, with one put first, before the other steps see the frame).
// InputError unless 0 <= black < white <= 255.
std::string with_levels(const std::string& pipeline, const filter::Levels& levels);

}  // namespace multiscope::web
