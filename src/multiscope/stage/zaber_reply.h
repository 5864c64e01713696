#pragma once
// Zaber ASCII messages, parsed and formatted by pure functions (no port, no
// state), so that they can be tested and fuzzed on their own. A line that
// does not have the protocol's form is a GarbledReply naming it.
//
//   command  /1 1 07 move abs 10000         device, axis, message id, command
//   reply    @01 1 07 OK BUSY -- 0           OK|RJ, IDLE|BUSY, warning flag, data
//   info     #01 1 07 some text
//   alert    !01 1 IDLE --                   sent by the device on its own
// A message may end with a checksum (":XX"), which is checked.
#include <string>

namespace multiscope::stage {

struct ZaberMessage {
  char type = '@';  // '@' reply, '#' info, '!' alert
  int device = 0, axis = 0;
  int id = -1;              // the message id, -1 = none
  bool ok = true;           // reply: OK (true) or RJ
  bool busy = false;        // reply and alert: BUSY or IDLE
  std::string flag = "--";  // the highest-priority warning flag
  std::string data;         // the rest (a value, a rejection reason)
};

ZaberMessage parse_zaber_message(const std::string& line);
// "/1 1 07 move abs 10000\n" (id -1: no id).
std::string format_zaber_command(int device, int axis, int id, const std::string& command);

bool zaber_flag_is_fault(const std::string& flag);  // F...
// "FS (stalled and stopped)".
std::string zaber_flag_text(const std::string& flag);
// "BADDATA (the data is out of range or not a number)".
std::string zaber_rejection_text(const std::string& reason);

}  // namespace multiscope::stage
