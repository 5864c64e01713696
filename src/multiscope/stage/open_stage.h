#pragma once
// Opens the stage a stage URI names (stage_uri.h). `sim` is a SimulatedStage
// on its own clock (whoever runs it advances it); a device URI connects to
// its controller and returns once the on-connect queries have answered.
#include <memory>
#include <string>

#include "multiscope/stage/device_stage.h"
#include "multiscope/stage/stage.h"
#include "multiscope/stage/stage_uri.h"

namespace multiscope::stage {

// InputError for a bad URI or a travel that does not fit the controller's,
// RuntimeFailure when the controller cannot be reached or does not answer.
std::unique_ptr<Stage> open_stage(const std::string& uri, const StageTravel& travel);
// The protocol layer of a device URI, not yet connected (InputError for `sim`).
std::unique_ptr<Controller> make_controller(const StageUri& uri);
// A device URI only (InputError for `sim`).
std::unique_ptr<DeviceStage> open_device_stage(const StageUri& uri, const StageTravel& travel);

}  // namespace multiscope::stage
