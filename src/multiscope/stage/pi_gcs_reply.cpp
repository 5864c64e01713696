#include "multiscope/stage/pi_gcs_reply.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "multiscope/stage/controller.h"

namespace multiscope::stage {

namespace {

std::string trimmed(std::string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return std::string(s.substr(a, b - a));
}

std::string shown(std::string_view s) {
  std::string out;
  for (unsigned char c : s.substr(0, 60)) out.push_back(c >= 32 && c < 127 ? char(c) : '?');
  return "'" + out + (s.size() > 60 ? "...'" : "'");
}

bool is_axis_id(const std::string& a) {
  if (a.empty() || a.size() > 16) return false;
  for (char c : a)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') return false;
  return true;
}

}  // namespace

bool gcs_line_continues(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return !line.empty() && line.back() == ' ';
}

std::vector<std::pair<std::string, std::string>> parse_gcs_axis_values(const std::vector<std::string>& lines) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& raw : lines) {
    const std::string line = trimmed(raw);
    const auto eq = line.find('=');
    if (eq == std::string::npos) throw GarbledReply("garbled reply: " + shown(raw) + " is not AXIS=VALUE");
    std::string axis = trimmed(line.substr(0, eq)), value = trimmed(line.substr(eq + 1));
    if (!is_axis_id(axis) || value.empty()) throw GarbledReply("garbled reply: " + shown(raw) + " is not AXIS=VALUE");
    out.emplace_back(std::move(axis), std::move(value));
  }
  return out;
}

std::map<std::string, double> parse_gcs_axis_numbers(const std::vector<std::string>& lines,
                                                     const std::vector<std::string>& axes) {
  std::map<std::string, double> out;
  for (const auto& [axis, text] : parse_gcs_axis_values(lines)) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text.c_str(), &end);
    if (errno != 0 || end != text.c_str() + text.size() || !std::isfinite(v))
      throw GarbledReply("garbled reply: axis " + axis + " value " + shown(text) + " is not a number");
    out[axis] = v;
  }
  for (const std::string& a : axes)
    if (!out.count(a)) throw GarbledReply("garbled reply: no value for axis " + a);
  return out;
}

std::map<std::string, bool> parse_gcs_axis_flags(const std::vector<std::string>& lines,
                                                 const std::vector<std::string>& axes) {
  std::map<std::string, bool> out;
  for (const auto& [axis, text] : parse_gcs_axis_values(lines)) {
    if (text != "0" && text != "1")
      throw GarbledReply("garbled reply: axis " + axis + " flag " + shown(text) + " is not 0 or 1");
    out[axis] = text == "1";
  }
  for (const std::string& a : axes)
    if (!out.count(a)) throw GarbledReply("garbled reply: no value for axis " + a);
  return out;
}

std::vector<std::string> parse_gcs_axis_ids(const std::vector<std::string>& lines) {
  std::vector<std::string> out;
  for (const std::string& raw : lines) {
    const std::string a = trimmed(raw);
    if (!is_axis_id(a)) throw GarbledReply("garbled reply: " + shown(raw) + " is not an axis id");
    out.push_back(a);
  }
  if (out.empty()) throw GarbledReply("garbled reply: no axes");
  return out;
}

int parse_gcs_error(const std::string& line) {
  const std::string t = trimmed(line);
  const bool negative = !t.empty() && t[0] == '-';
  const std::string digits = negative ? t.substr(1) : t;
  if (digits.empty() || digits.size() > 9)
    throw GarbledReply("garbled reply: " + shown(line) + " is not an error code");
  for (char c : digits)
    if (!std::isdigit(static_cast<unsigned char>(c)))
      throw GarbledReply("garbled reply: " + shown(line) + " is not an error code");
  const int v = std::atoi(digits.c_str());
  return negative ? -v : v;
}

unsigned parse_gcs_motion_mask(const std::string& line) {
  std::string t = trimmed(line);
  if (t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X')) t = t.substr(2);
  if (t.empty() || t.size() > 8) throw GarbledReply("garbled reply: " + shown(line) + " is not a motion mask");
  for (char c : t)
    if (!std::isxdigit(static_cast<unsigned char>(c)))
      throw GarbledReply("garbled reply: " + shown(line) + " is not a motion mask");
  return unsigned(std::strtoul(t.c_str(), nullptr, 16));
}

std::string pi_error_meaning(int code) {
  struct Entry {
    int code;
    const char* meaning;
  };
  // From PI's published GCS error list (the controller errors a stage meets).
  static constexpr Entry kErrors[] = {
      {0, "No error"},
      {1, "Parameter syntax error"},
      {2, "Unknown command"},
      {3, "Command length out of limits or command buffer overrun"},
      {4, "Error while scanning"},
      {5, "Unallowable move attempted on unreferenced axis, or move attempted with servo off"},
      {6, "Parameter for SGA not valid"},
      {7, "Position out of limits"},
      {8, "Velocity out of limits"},
      {9, "Attempt to set pivot point while U, V and W not all 0"},
      {10, "Controller was stopped by command"},
      {11, "Parameter for SST or for one of the embedded scan algorithms out of range"},
      {12, "Invalid axis combination for fast scan"},
      {13, "Parameter for NAV out of range"},
      {14, "Invalid analog channel"},
      {15, "Invalid axis identifier"},
      {16, "Invalid stage name"},
      {17, "Parameter out of range"},
      {18, "Invalid macro name"},
      {19, "Error while recording macro"},
      {20, "Macro not found"},
      {21, "Axis has no brake"},
      {22, "Axis identifier specified more than once"},
      {23, "Illegal axis"},
      {24, "Incorrect number of parameters"},
      {25, "Invalid floating point number"},
      {26, "Parameter missing"},
      {27, "Soft limit out of range"},
      {31, "Axis has no reference sensor"},
      {32, "Axis has no limit switch"},
      {34, "Command not allowed for selected stage(s)"},
      {45, "Referencing failed"},
      {49, "Move to limit switch failed"},
      {50, "Attempt to reference axis with referencing disabled"},
      {51, "Selected axis is controlled by joystick"},
      {52, "Controller detected communication error"},
      {53, "MOV! motion still in progress"},
      {54, "Unknown parameter"},
      {60, "Protected parameter: current command level (CCL) too low"},
      {63, "Initialization still in progress"},
      {73, "Motion commands are not allowed when wave generator output is active"},
      {76, "Interface buffer did overrun and command could not be received correctly"},
      {83, "Joystick is active"},
      {84, "Motor is off"},
      {88, "Move without referenced stage"},
      {89, "Command not allowed in current motion mode"},
      {91, "Move not possible, would cause collision"},
      {93, "Command not allowed while the affected axis or its master is in motion"},
      {200, "No stage connected to axis"},
      {214, "Position calculations failed"},
      {215, "The connection between controller and stage may be broken"},
      {216, "The connected stage has driven into a limit switch"},
  };
  for (const Entry& e : kErrors)
    if (e.code == code) return e.meaning;
  return "an error code this driver does not know (see the controller's manual)";
}

std::string pi_error_text(int code) { return "PI error " + std::to_string(code) + " (" + pi_error_meaning(code) + ")"; }

}  // namespace multiscope::stage
