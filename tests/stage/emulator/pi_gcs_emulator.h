#pragma once
// A PI GCS 2.0 controller, written from PI's public command descriptions:
// *IDN?, SAI?, POS?, ONT?, SVO?, FRF?, TMN?, TMX?, VEL?, MOV?, ERR?, SVO,
// FRF, MOV, MVR, VEL, STP, HLT and the single bytes #5, #7 and #24. Commands
// are silent; an error is kept (the first one) until ERR? reads it. After
// power-up the axes are unreferenced with the servo off: MOV fails with
// error 5 until SVO and FRF have run. Multi-line replies end every line but
// the last with a space.
#include <array>
#include <vector>

#include "protocol_emulator.h"

namespace multiscope::emulator {

struct PiConfig {
  int axes = 3;
  std::array<double, 3> min_mm{-2, -2, 0}, max_mm{2, 2, 4};
  std::array<double, 3> start_mm{0.3, -0.2, 0};
  double velocity_mm_s = 1, max_velocity_mm_s = 10;
  double settle_s = 0.02;
  bool referenced = false;  // as after power-up unless told
};

class PiGcsEmulator : public ProtocolEmulator {
 public:
  explicit PiGcsEmulator(const PiConfig& c);
  std::string feed(std::string& pending, double now) override;
  void tick(double now) override;
  nlohmann::json status(double now) override;

 private:
  std::string command(const std::string& line, double now);
  std::string single_byte(char c, double now);
  std::string axis_reply(const std::vector<int>& axes, const std::function<std::string(int)>& value) const;
  bool axes_of(const std::vector<std::string>& args, std::vector<int>& out);
  std::string move(const std::vector<std::string>& args, bool relative, double now);
  void halt(double now);
  void error(int e) {
    if (error_ == 0) error_ = e;
  }
  int index(const std::string& id) const;

  std::vector<std::string> ids_;
  std::vector<EmulatedAxis> axes_;
  std::vector<bool> servo_, referenced_, referencing_;
  std::vector<double> velocity_;
  double max_velocity_;
  int error_ = 0;
  int late_error_ = 0;  // set when the running move settles (fault)
  bool late_armed_ = false;
};

}  // namespace multiscope::emulator
