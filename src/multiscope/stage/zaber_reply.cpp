#include "multiscope/stage/zaber_reply.h"

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <vector>

#include "multiscope/stage/controller.h"

namespace multiscope::stage {

namespace {

[[noreturn]] void garbled(const std::string& line, const std::string& why) {
  std::string shown;
  for (unsigned char c : line.substr(0, 60)) shown.push_back(c >= 32 && c < 127 ? char(c) : '?');
  throw GarbledReply("garbled reply: '" + shown + (line.size() > 60 ? "...'" : "'") + " " + why);
}

bool digits(const std::string& s, size_t max_len) {
  if (s.empty() || s.size() > max_len) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

// The checksum is the two's complement of the low byte of the sum of every
// character after the message type and before the colon.
void check_checksum(const std::string& line, std::string& body) {
  const auto colon = line.rfind(':');
  if (colon == std::string::npos || colon + 3 != line.size() ||
      !std::isxdigit(static_cast<unsigned char>(line[colon + 1])) ||
      !std::isxdigit(static_cast<unsigned char>(line[colon + 2])))
    return;
  unsigned sum = 0;
  for (size_t i = 1; i < colon; ++i) sum += static_cast<unsigned char>(line[i]);
  const unsigned want = (256 - (sum & 0xff)) & 0xff;
  const unsigned got = unsigned(std::strtoul(line.substr(colon + 1).c_str(), nullptr, 16));
  if (want != got) garbled(line, "has a wrong checksum");
  body = line.substr(0, colon);
}

}  // namespace

ZaberMessage parse_zaber_message(const std::string& raw) {
  std::string line = raw;
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  if (line.size() < 4 || (line[0] != '@' && line[0] != '#' && line[0] != '!'))
    garbled(raw, "is not a reply (@), info (#) or alert (!)");
  std::string body = line;
  check_checksum(line, body);
  std::vector<std::string> t;
  std::istringstream in(body.substr(1));
  for (std::string w; in >> w;) t.push_back(w);
  ZaberMessage m;
  m.type = line[0];
  if (t.size() < 2 || !digits(t[0], 2) || !digits(t[1], 1)) garbled(raw, "has no device and axis number");
  m.device = std::atoi(t[0].c_str());
  m.axis = std::atoi(t[1].c_str());
  size_t i = 2;
  if (m.type != '!' && i < t.size() && t[i].size() == 2 && digits(t[i], 2)) m.id = std::atoi(t[i++].c_str());
  if (m.type == '@') {
    if (i >= t.size() || (t[i] != "OK" && t[i] != "RJ")) garbled(raw, "has no OK or RJ");
    m.ok = t[i++] == "OK";
  }
  if (m.type == '@' || m.type == '!') {
    if (i >= t.size() || (t[i] != "IDLE" && t[i] != "BUSY")) garbled(raw, "has no IDLE or BUSY");
    m.busy = t[i++] == "BUSY";
    if (i >= t.size() || t[i].size() != 2) garbled(raw, "has no warning flag");
    m.flag = t[i++];
    if (m.flag != "--" &&
        (!std::isupper(static_cast<unsigned char>(m.flag[0])) || !std::isupper(static_cast<unsigned char>(m.flag[1]))))
      garbled(raw, "has a warning flag that is not two capitals");
  }
  for (; i < t.size(); ++i) m.data += (m.data.empty() ? "" : " ") + t[i];
  return m;
}

std::string format_zaber_command(int device, int axis, int id, const std::string& command) {
  char head[32];
  if (id >= 0)
    std::snprintf(head, sizeof head, "/%d %d %02d", device, axis, id % 100);
  else
    std::snprintf(head, sizeof head, "/%d %d", device, axis);
  return std::string(head) + (command.empty() ? "" : " " + command) + "\n";
}

bool zaber_flag_is_fault(const std::string& flag) { return flag.size() == 2 && flag[0] == 'F'; }

std::string zaber_flag_text(const std::string& flag) {
  struct Entry {
    const char* flag;
    const char* meaning;
  };
  // From Zaber's ASCII protocol manual: F = fault, W = warning, N = notice.
  static constexpr Entry kFlags[] = {
      {"FD", "driver disabled"},
      {"FQ", "encoder error"},
      {"FS", "stalled and stopped"},
      {"FT", "excessive twist"},
      {"FB", "stream bounds error"},
      {"FP", "interpolated path deviation"},
      {"FE", "limit error"},
      {"FM", "hardware emergency stop"},
      {"FZ", "peripheral inactive"},
      {"FO", "driver over temperature or over current"},
      {"FC", "current inrush error"},
      {"WH", "device not homed: run home first"},
      {"WR", "no reference position: run home first"},
      {"WL", "unexpected limit trigger"},
      {"WV", "voltage out of range"},
      {"WT", "system temperature high"},
      {"WM", "displaced when stationary"},
      {"WP", "invalid calibration"},
      {"NC", "manual control"},
      {"NI", "command interrupted"},
      {"ND", "stream discontinuity"},
      {"NU", "setting update pending"},
      {"NJ", "joystick calibrating"},
  };
  for (const Entry& e : kFlags)
    if (flag == e.flag) return flag + " (" + e.meaning + ")";
  const char* kind = flag.empty() ? "" : flag[0] == 'F' ? "a fault" : flag[0] == 'W' ? "a warning" : "a notice";
  return flag + " (" + kind + " this driver does not know; see the device's manual)";
}

std::string zaber_rejection_text(const std::string& reason) {
  struct Entry {
    const char* reason;
    const char* meaning;
  };
  static constexpr Entry kReasons[] = {
      {"AGAIN", "the device cannot do it now; try again"},
      {"BADAXIS", "no such axis"},
      {"BADCOMMAND", "the device does not know the command"},
      {"BADDATA", "the data is out of range or not a number"},
      {"BADMESSAGEID", "the message id is not a number 0..99"},
      {"DEVICEONLY", "the command needs axis 0"},
      {"DRIVERDISABLED", "the driver is disabled: a fault, or it was turned off"},
      {"FULL", "the device's buffer is full"},
      {"INACTIVE", "the axis has no active peripheral"},
      {"LOCKSTEP", "the axis is in a lockstep group"},
      {"NOACCESS", "the access level is too low"},
      {"NOTSUPPORTED", "the device does not support it"},
      {"PARKED", "the device is parked"},
      {"REMOTE", "the axis is under remote control"},
      {"STATUSBUSY", "the device is busy"},
      {"SYSTEMERROR", "the device has a system error"},
  };
  for (const Entry& e : kReasons)
    if (reason == e.reason) return reason + " (" + e.meaning + ")";
  return (reason.empty() ? std::string("no reason") : reason) + " (a rejection this driver does not know)";
}

}  // namespace multiscope::stage
