#pragma once
// A chain of Zaber ASCII devices, written from Zaber's public protocol
// manual: `/DEVICE AXIS [ID] command [data]`, replies `@DD A [ID] OK|RJ
// IDLE|BUSY FLAG data` (CR LF). Commands: (empty), get pos, get
// limit.min, get limit.max, get maxspeed, set maxspeed, get device.id,
// move abs, move rel, home, stop, warnings [clear]. After power-up an axis
// has flag WR (no reference position) until it is homed. Device numbers no
// device has are not answered; an unknown command is RJ BADCOMMAND. A fault
// stops the axis and is also sent as an alert (`!DD A IDLE FS`).
#include <array>
#include <vector>

#include "protocol_emulator.h"

namespace multiscope::emulator {

struct ZaberConfig {
  int devices = 1, axes = 3;
  long long min_steps = 0, max_steps = 40000;
  std::array<long long, 3> start_steps{22000, 18000, 0};
  long long maxspeed = 16384;  // microsteps/s x 1.6384: 10000 microsteps/s
  double settle_s = 0.02;
  bool referenced = false;
};

class ZaberEmulator : public ProtocolEmulator {
 public:
  explicit ZaberEmulator(const ZaberConfig& c);
  std::string feed(std::string& pending, double now) override;
  void tick(double now) override;
  nlohmann::json status(double now) override;
  std::string take_alerts() override;

 private:
  struct Axis {
    EmulatedAxis motion;
    long long maxspeed;
    bool homed;
    std::string fault;        // a fault flag (F.), "" = none
    double stall_at = 1e300;  // fault: the position where the next move stalls
    std::string stall_flag;   // and the fault flag it then has
    bool homing = false;
  };
  std::string command(const std::string& line, double now);
  std::string axis_command(int device, int axis, const std::vector<std::string>& c, double now, bool& ok,
                           std::string& data);
  std::string flag(const Axis& a) const;
  Axis& at(int device, int axis) { return axes_[size_t((device - 1) * per_device_ + axis - 1)]; }

  int devices_, per_device_;
  std::vector<Axis> axes_;
  std::string alerts_;
};

}  // namespace multiscope::emulator
