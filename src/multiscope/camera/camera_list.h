#pragma once
// The cameras attached to this machine, each with the source URI that opens
// it: GenICam cameras that Aravis finds (GigE Vision on every network
// interface, USB3 Vision) and V4L2 capture devices. For `multiscope camera
// list` and `multiscope devices`.
#include <string>
#include <vector>

namespace multiscope::camera {

struct CameraDevice {
  std::string source;  // what opens it: "aravis:Aravis-Fake-GV01", "device:0"
  std::string kind;    // "aravis" or "v4l2"
  std::string id;      // Aravis's device id, or the device node
  std::string vendor, model, serial;
  std::string address;   // IP address, USB bus id or V4L2 bus info
  std::string protocol;  // "GigEVision", "USB3Vision", "V4L2"
};

// GenICam cameras first (discovery takes about a second), then V4L2 devices
// in node order. A V4L2 node that cannot be opened or does not capture is
// left out; nothing here throws for a machine without cameras.
std::vector<CameraDevice> list_cameras();

}  // namespace multiscope::camera
