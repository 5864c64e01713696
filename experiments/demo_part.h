#pragma once
// The demo's part: the simulator's IC, taught into the parts database on a
// fresh set-up so that the demo (and `multiscope task center --part IC`)
// finds it there like any part taught by hand.
#include "multiscope/db/parts_db.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/sim/microscope.h"

namespace multiscope::experiments {

inline constexpr const char* kDemoPartName = "IC";

// The simulator's IC's heights and lead span, as the parts database holds them.
db::PartShape demo_part_shape(const sim::PartSpec& spec);

// When the database has no part IC: renders the simulator's views at the
// stage origin with the part's top focused in the high zoom (autofocus on the
// stage's z), runs them through the rig's camera pipelines, and teaches
// the scene's first part named IC (its body and leads) through the rig's
// geometry. True when it added the part. InputError when the scene has no
// IC or the rig and simulator disagree on the number of cameras. A part IC
// without heights (a database from before they were kept) gets the
// simulator's default IC's.
bool ensure_demo_part(db::PartsDb& db, const rig::RigConfig& rig, const sim::MicroscopeSimulator& simulator);

}  // namespace multiscope::experiments
