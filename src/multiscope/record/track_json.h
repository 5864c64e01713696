#pragma once
// The tracker's results of one frame as a JSON object (every field of
// track::TrackFrame, numbers exact), as events.jsonl keeps them, and back:
// a replay's results can be compared with the recorded ones bit for bit.
#include <nlohmann/json.hpp>

#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::record {

nlohmann::json track_frame_json(const track::TrackFrame& f);
// InputError naming `what` when a field is missing or of the wrong type.
track::TrackFrame track_frame_from_json(const nlohmann::json& j, const std::string& what);

}  // namespace multiscope::record
