#pragma once
// The emulators' motion: an axis that travels at its speed toward its target
// (motion takes time), then settles for a while before it is on target, and
// never leaves its travel: a target outside it is refused by the protocol
// and counted as a violation (the tests read the count: a driver must never
// send one). Positions are in the controller's units (PI: mm, Zaber:
// microsteps); time is seconds on the emulator's clock.
#include <string>

namespace multiscope::emulator {

// Faults a test injects; each "next move" fault is used up by one move.
struct Faults {
  bool no_reply = false;             // answer nothing at all
  int garbage = 0;                   // the next N replies are junk
  int reject_error = 0;              // PI: the next move is refused with this error
  int late_error = 0;                // PI: the next move runs and then sets this error
  std::string reject_reason;         // Zaber: the next move is rejected (RJ) with this reason
  std::string fault_flag;            // Zaber: the next move stops half-way with this fault flag
  bool busy_forever = false;         // the next move never settles
  bool disconnect_mid_move = false;  // the next move drops the connection half-way
  double slow_settle_s = 0;          // the next move settles this long
};

class EmulatedAxis {
 public:
  EmulatedAxis(double min, double max, double speed, double settle_s, double start)
      : min_(min), max_(max), speed_(speed), settle_s_(settle_s), pos_(start), target_(start) {}

  bool within(double v) const { return v >= min_ && v <= max_; }
  // Starts a move (the protocol checked the target is within travel).
  void start(double now, double target, double settle_s, bool busy_forever);
  void update(double now);
  void stop(double now);
  // Stops where it is now and stays there (a stall).
  void stall(double now) { stop(now); }
  bool moving() const { return moving_; }
  bool stuck() const { return busy_forever_; }  // busy forever (fault)
  bool on_target(double now) const;
  bool busy(double now) const { return moving_ || !on_target(now); }
  // Seconds of travel left to the target.
  double time_to_target() const;
  double position() const { return pos_; }
  double target() const { return target_; }
  double min() const { return min_; }
  double max() const { return max_; }
  double speed() const { return speed_; }
  void set_speed(double s) { speed_ = s; }
  // Where the axis was at its worst outside the travel (0 = never).
  double worst_excursion() const { return worst_; }

 private:
  double min_, max_, speed_, settle_s_;
  double pos_, target_;
  double move_settle_s_ = 0;
  double arrived_t_ = -1e9;
  double t_ = 0;
  bool moving_ = false, busy_forever_ = false;
  double worst_ = 0;
};

}  // namespace multiscope::emulator
