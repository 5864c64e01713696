#pragma once
// The text of a GenICam camera source, "aravis:DEVICE_ID[?option=value&...]",
// parsed and checked before any camera is touched. Lower-case options are
// ours; an option that starts with an upper-case letter is a GenICam feature
// of the camera, set as given (BinningHorizontal=2).
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace multiscope::camera {

enum class Trigger { off, software, line0 };

struct AravisOptions {
  std::string device_id;  // as `camera list` shows it ("Aravis-Fake-GV01"), or an IP address
  std::optional<int> width_px, height_px, offset_x_px, offset_y_px;
  std::optional<std::string> pixel_format;  // a PFNC name the camera offers
  std::optional<double> exposure_us, gain, fps;
  Trigger trigger = Trigger::off;  // always set: a camera keeps what its last client left
  // GigE Vision packet size in bytes, 0 = negotiate. Unset, a GigE camera
  // still gets 1500 (plain Ethernet): it keeps whatever its last client set.
  std::optional<int> packet_size;
  double timeout_s = 2.0;  // for one frame before the camera is probed and, silent, declared gone
  int buffers = 8;         // frames the stream holds before it drops
  std::vector<std::pair<std::string, std::string>> features;  // GenICam features, in URI order
};

// InputError naming the URI and the option: an unknown option, a bad or
// repeated value, no device id.
AravisOptions parse_aravis_uri(const std::string& uri);

// The options this source takes, for messages and `camera info`.
const std::vector<std::string>& aravis_option_names();

}  // namespace multiscope::camera
