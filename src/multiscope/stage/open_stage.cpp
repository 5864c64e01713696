#include "multiscope/stage/open_stage.h"

#include "multiscope/common/error.h"
#include "multiscope/stage/pi_gcs_controller.h"
#include "multiscope/stage/simulated_stage.h"
#include "multiscope/stage/zaber_controller.h"

namespace multiscope::stage {

std::unique_ptr<Controller> make_controller(const StageUri& uri) {
  switch (uri.driver) {
    case StageDriver::pi_gcs:
      return std::make_unique<PiGcsController>(uri);
    case StageDriver::zaber:
      return std::make_unique<ZaberController>(uri);
    case StageDriver::simulated:
      break;
  }
  throw InputError("stage URI '" + uri.text + "': not a device");
}

std::unique_ptr<DeviceStage> open_device_stage(const StageUri& uri, const StageTravel& travel) {
  std::unique_ptr<Controller> c = make_controller(uri);
  DeviceStageOptions o;
  o.move_margin_s = uri.move_margin_s;
  return std::make_unique<DeviceStage>(std::move(c), travel, o);
}

std::unique_ptr<Stage> open_stage(const std::string& text, const StageTravel& travel) {
  const StageUri uri = parse_stage_uri(text);
  if (uri.driver == StageDriver::simulated) return std::make_unique<SimulatedStage>(travel);
  return open_device_stage(uri, travel);
}

}  // namespace multiscope::stage
