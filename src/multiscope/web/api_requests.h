#pragma once
// The web API's requests read from their text: the JSON bodies of the POST
// routes and the numbers of the query strings and paths, as pure functions
// (no server, no socket), so that web_node.cpp stays the routes and the
// parsing can be tested and fuzzed on its own. Every bad request is an
// InputError naming the field (the route answers 400).
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace multiscope::web {

// A request body: empty is {}; anything but a JSON object is an InputError.
nlohmann::json request_body(const std::string& body);
// The number `key` of a body, `fallback` when absent; InputError when it is
// not a finite number.
double number_field(const nlohmann::json& body, const char* key, double fallback);
// The string `key` of a body, `fallback` when absent; InputError when it is
// not a string.
std::string string_field(const nlohmann::json& body, const char* key, const std::string& fallback);
// A whole non-negative number in decimal, or InputError naming `what`.
std::uint64_t whole_number(const std::string& text, const std::string& what);
// A query parameter that is a whole number (fallback when absent).
std::uint64_t query_number(const std::multimap<std::string, std::string>& params, const std::string& name,
                           std::uint64_t fallback);
// The N of /api/views/N/...: at most 1000 (the route then asks the vision link).
int view_index(const std::string& text);

// GET /api/frames?after=SEQ&max_age_ms=MS: frames newer than SEQ, and no
// older than MS when they are sent (a page that wants a fresh frame, not the
// one that has been waiting); at most a minute, none when absent.
struct FramesQuery {
  std::uint64_t after = 0;
  std::optional<std::uint64_t> max_age_ms;
};
FramesQuery parse_frames_query(const std::multimap<std::string, std::string>& params);

struct JogRequest {
  double dx_um = 0, dy_um = 0;
};
struct MoveToRequest {
  double x_um = 0, y_um = 0;
};
struct LevelsRequest {
  double black = 0, white = 255;
};
struct CenterRequest {
  std::string part;
  int view = 0;
  double x_px = 0, y_px = 0;
};
// The part clicked in a view, and its goal: a site, or a pixel of a view (the
// goal's centre, world) and an angle.
struct AssembleRequest {
  CenterRequest part;
  std::string site;
  int goal_view = 0;
  double goal_x_px = 0, goal_y_px = 0, angle_deg = 0;
};

// One sample of the page's gamepad (POST /api/master), for the operator
// node. The types are checked here; the values (deflections in [-1, 1], the
// scale, the device) by the operator node, which knows the rig.
struct MasterRequest {
  std::uint64_t seq = 0;
  double vx = 0, vy = 0, vz = 0;
  bool dead_man = false, take_over = false, hand_back = false, resume = true;
  std::string device = "stage", source;
  double scale_um_s = 0;
};

JogRequest parse_jog(const std::string& body);
MoveToRequest parse_move_to(const std::string& body);  // x_um and y_um required
std::string parse_stop_reason(const std::string& body);
// {part, view, x_px, y_px, site} or {..., goal_view, goal_x_px, goal_y_px, angle_deg}.
AssembleRequest parse_assemble(const std::string& body, std::size_t views);
LevelsRequest parse_levels(const std::string& body);  // black and white required
// part required; view one of `views` views.
CenterRequest parse_center(const std::string& body, std::size_t views);
// seq (a whole number) and scale_um_s required.
MasterRequest parse_master(const std::string& body);
// POST /api/focus: the part's name, required.
std::string parse_focus_part(const std::string& body);

}  // namespace multiscope::web
