#pragma once
// A master device on another machine or process: the operator page's gamepad
// (the browser's Gamepad API), whose samples the web node relays to the
// operator node as MasterInput requests. The operator node applies to them
// the same dead-man rule and input timeout as to a master of its own: a page
// that stops sending is a silent device.
#include <cstdint>
#include <optional>
#include <string>

#include "multiscope/net/protocol.h"
#include "multiscope/nodes/master_device.h"

namespace multiscope::nodes {

struct RelayedMasterLimits {
  bool arm = false;           // the rig has a manipulator the motion may drive
  double max_scale_um_s = 0;  // the fastest full deflection accepted (the devices' top speed)
};

class RelayedMaster : public MasterDevice {
 public:
  explicit RelayedMaster(RelayedMasterLimits limits) : limits_(limits) {}
  // Why the sample is refused ("" when it is taken): a deflection outside
  // [-1, 1] or not a number, a scale out of (0, max], an unknown device, the
  // arm on a rig without one. An older or repeated seq is not refused but
  // ignored (a late HTTP request overtaken by a newer one): `ignored` says so.
  std::string offer(const net::pb::MasterInput& input, bool* ignored = nullptr);
  std::optional<MasterSample> poll() override;
  void apply_force(const cv::Point3d&) override {}  // a gamepad renders no force
  std::string describe() const override { return "the operator page's master (relayed)"; }
  std::uint64_t last_seq() const { return last_seq_; }
  const std::string& source() const { return source_; }

 private:
  RelayedMasterLimits limits_;
  std::uint64_t last_seq_ = 0;
  std::string source_;
  std::optional<MasterSample> pending_;  // the newest sample since the last poll, presses of all of them
};

}  // namespace multiscope::nodes
