#pragma once
// Stage URIs: which driver runs the stage, over which port, with which axes
// and units (docs/devices.md).
//
//   sim                                    the simulated stage
//   pi-gcs:tcp://HOST[:PORT]               PI GCS 2.0 over TCP (port 50000)
//   pi-gcs:serial:///dev/ttyUSB0[?baud=N]  PI GCS 2.0 over a serial port
//   zaber:serial:///dev/ttyUSB0[?baud=N]   Zaber ASCII over a serial port
//   zaber:tcp://HOST:PORT                  Zaber ASCII over TCP
//
// Options after `?`, joined by `&`: baud (serial only, default 115200),
// axes (x, y[, z] to controller axes: PI axis ids, Zaber DEVICE:AXIS),
// um_per_step (Zaber, required: the microstep size), um_per_unit (PI,
// default 1000: the controller works in mm), origin_um (the controller
// position, in um, that is the stage's (0, 0, 0)), timeout_s (per reply,
// default 2), margin_s (added to a move's own timeout, default 2).
// A bad URI is an InputError naming the part that is wrong.
#include <array>
#include <string>
#include <vector>

namespace multiscope::stage {

struct PortAddress {
  enum class Kind { serial, tcp };
  Kind kind = Kind::serial;
  std::string device;  // serial: the device path
  int baud = 115200;   // serial
  std::string host;    // tcp
  int port = 0;        // tcp
  // "serial:///dev/ttyUSB0" or "tcp://host:port".
  std::string describe() const;
};

enum class StageDriver { simulated, pi_gcs, zaber };

// One controller axis: PI's axis id ("1", "X"), or Zaber's device and axis.
struct ControllerAxis {
  std::string pi_id;
  int zaber_device = 0, zaber_axis = 0;
  std::string describe() const;  // "1", "device 2 axis 1"
};

struct StageUri {
  std::string text;
  StageDriver driver = StageDriver::simulated;
  PortAddress port;
  std::vector<ControllerAxis> axes;  // x, y[, z]; empty = the driver's default
  double um_per_step = 0;            // Zaber
  double um_per_unit = 1000;         // PI
  std::array<double, 3> origin_um{0, 0, 0};
  double reply_timeout_s = 2;
  double move_margin_s = 2;
  std::string driver_name() const;  // "sim", "pi-gcs", "zaber"
};

StageUri parse_stage_uri(const std::string& text);

}  // namespace multiscope::stage
