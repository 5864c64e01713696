#include "multiscope/web/api_requests.h"

#include <charconv>
#include <cmath>

#include "multiscope/common/error.h"

namespace multiscope::web {

using nlohmann::json;

json request_body(const std::string& body) {
  if (body.empty()) return json::object();
  json j = json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw InputError("request body: not a JSON object");
  return j;
}

double number_field(const json& body, const char* key, double fallback) {
  if (!body.contains(key)) return fallback;
  if (!body.at(key).is_number()) throw InputError(std::string(key) + ": not a number");
  return body.at(key).get<double>();
}

// json::value() throws json's own type_error for a value of another type
// (an internal error, 500): {"part": 240} reached the page as one, as the
// fuzzer found.
std::string string_field(const json& body, const char* key, const std::string& fallback) {
  if (!body.contains(key)) return fallback;
  if (!body.at(key).is_string()) throw InputError(std::string(key) + ": not a string");
  return body.at(key).get<std::string>();
}

std::uint64_t whole_number(const std::string& text, const std::string& what) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || p != end)
    throw InputError(what + ": '" + text + "' is not a whole non-negative number");
  return v;
}

std::uint64_t query_number(const std::multimap<std::string, std::string>& params, const std::string& name,
                           std::uint64_t fallback) {
  const auto it = params.find(name);
  if (it == params.end()) return fallback;
  return whole_number(it->second, "query parameter " + name);
}

FramesQuery parse_frames_query(const std::multimap<std::string, std::string>& params) {
  FramesQuery q;
  q.after = query_number(params, "after", 0);
  if (params.count("max_age_ms")) {
    q.max_age_ms = query_number(params, "max_age_ms", 0);
    if (*q.max_age_ms > 60000)
      throw InputError("query parameter max_age_ms: " + std::to_string(*q.max_age_ms) + " is above 60000");
  }
  return q;
}

int view_index(const std::string& text) {
  const std::uint64_t v = whole_number(text, "view");
  if (v > 1000) throw InputError("view " + text + ": no such view");
  return int(v);
}

JogRequest parse_jog(const std::string& body) {
  const json b = request_body(body);
  return {number_field(b, "dx_um", 0), number_field(b, "dy_um", 0)};
}

MoveToRequest parse_move_to(const std::string& body) {
  const json b = request_body(body);
  if (!b.contains("x_um") || !b.contains("y_um")) throw InputError("move_to: x_um and y_um are required");
  return {number_field(b, "x_um", 0), number_field(b, "y_um", 0)};
}

std::string parse_stop_reason(const std::string& body) {
  const json b = request_body(body);
  return string_field(b, "reason", "stop from the web page");
}

LevelsRequest parse_levels(const std::string& body) {
  const json b = request_body(body);
  if (!b.contains("black") || !b.contains("white")) throw InputError("levels: black and white are required");
  return {number_field(b, "black", 0), number_field(b, "white", 255)};
}

std::string parse_focus_part(const std::string& body) {
  const std::string part = string_field(request_body(body), "part", "");
  if (part.empty()) throw InputError("focus: part is required");
  return part;
}

namespace {
bool bool_field(const json& body, const char* key, bool fallback) {
  if (!body.contains(key)) return fallback;
  if (!body.at(key).is_boolean()) throw InputError(std::string(key) + ": not true or false");
  return body.at(key).get<bool>();
}
}  // namespace

MasterRequest parse_master(const std::string& body) {
  const json b = request_body(body);
  MasterRequest m;
  if (!b.contains("seq") || !b.at("seq").is_number_unsigned())
    throw InputError("master: seq, a whole non-negative number, is required");
  m.seq = b.at("seq").get<std::uint64_t>();
  if (!b.contains("scale_um_s")) throw InputError("master: scale_um_s is required");
  m.scale_um_s = number_field(b, "scale_um_s", 0);
  m.vx = number_field(b, "vx", 0);
  m.vy = number_field(b, "vy", 0);
  m.vz = number_field(b, "vz", 0);
  m.dead_man = bool_field(b, "dead_man", false);
  m.take_over = bool_field(b, "take_over", false);
  m.hand_back = bool_field(b, "hand_back", false);
  m.resume = bool_field(b, "resume", true);
  m.device = string_field(b, "device", "stage");
  m.source = string_field(b, "source", "");
  return m;
}

namespace {
int view_field(const json& b, const char* key, std::size_t views, const std::string& what) {
  // Checked as a double: a view of 1e300 converted to int first is undefined.
  const double view = number_field(b, key, 0);
  if (!(view >= 0 && view < double(views)) || view != std::floor(view))
    throw InputError(what + ": no view " + b.at(key).dump());
  return int(view);
}
}  // namespace

CenterRequest parse_center(const std::string& body, std::size_t views) {
  const json b = request_body(body);
  CenterRequest c;
  c.part = string_field(b, "part", "");
  if (c.part.empty()) throw InputError("center: part is required");
  c.view = view_field(b, "view", views, "center");
  c.x_px = number_field(b, "x_px", 0);
  c.y_px = number_field(b, "y_px", 0);
  return c;
}

AssembleRequest parse_assemble(const std::string& body, std::size_t views) {
  const json b = request_body(body);
  AssembleRequest a;
  a.part.part = string_field(b, "part", "");
  if (a.part.part.empty()) throw InputError("assemble: part is required");
  a.part.view = view_field(b, "view", views, "assemble");
  a.part.x_px = number_field(b, "x_px", 0);
  a.part.y_px = number_field(b, "y_px", 0);
  a.site = string_field(b, "site", "");
  if (a.site.empty() && !(b.contains("goal_x_px") && b.contains("goal_y_px")))
    throw InputError("assemble: a site, or goal_x_px and goal_y_px, is required");
  a.goal_view = view_field(b, "goal_view", views, "assemble goal");
  a.goal_x_px = number_field(b, "goal_x_px", 0);
  a.goal_y_px = number_field(b, "goal_y_px", 0);
  a.angle_deg = number_field(b, "angle_deg", 0);
  if (!std::isfinite(a.goal_x_px) || !std::isfinite(a.goal_y_px) || !std::isfinite(a.angle_deg))
    throw InputError("assemble: the goal must be finite");
  return a;
}

}  // namespace multiscope::web
