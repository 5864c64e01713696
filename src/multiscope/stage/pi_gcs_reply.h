#pragma once
// PI GCS 2.0 replies, parsed by pure functions (no port, no state), so that
// they can be tested and fuzzed on their own. A reply that does not have the
// form GCS gives it is a GarbledReply naming the offending text.
//
// A reply is one or more lines; every line but the last ends with a space
// before its LF. Axis replies have one `AXIS=VALUE` per line.
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace multiscope::stage {

// True when more lines of the same reply follow this one (it ends in ' ').
bool gcs_line_continues(std::string_view line);

// `AXIS=VALUE` lines (trailing continuation spaces allowed) in order.
std::vector<std::pair<std::string, std::string>> parse_gcs_axis_values(const std::vector<std::string>& lines);
// The values of `axes`, as numbers; every one of them must be there.
std::map<std::string, double> parse_gcs_axis_numbers(const std::vector<std::string>& lines,
                                                     const std::vector<std::string>& axes);
// The values of `axes`, as 0 / 1.
std::map<std::string, bool> parse_gcs_axis_flags(const std::vector<std::string>& lines,
                                                 const std::vector<std::string>& axes);
// SAI?: one axis id per line.
std::vector<std::string> parse_gcs_axis_ids(const std::vector<std::string>& lines);
// ERR?: the error code (0 = none).
int parse_gcs_error(const std::string& line);
// #5: the bit mask of moving axes (hexadecimal, with or without 0x).
unsigned parse_gcs_motion_mask(const std::string& line);

// PI's meaning of a controller error code ("Position out of limits").
std::string pi_error_meaning(int code);
// "PI error 7 (Position out of limits)".
std::string pi_error_text(int code);

}  // namespace multiscope::stage
