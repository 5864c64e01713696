#include "multiscope/record/track_json.h"

#include "multiscope/common/error.h"

namespace multiscope::record {

using nlohmann::json;

namespace {

json point(cv::Point2d p) { return json::array({p.x, p.y}); }
cv::Point2d point(const json& j) { return {j.at(0).get<double>(), j.at(1).get<double>()}; }

json view_json(const track::ViewObservation& o) {
  return {{"expected", o.expected}, {"found", o.found},         {"used", o.used},
          {"px", point(o.px)},      {"angle_deg", o.angle_deg}, {"score", o.score}};
}

json target_json(const track::TargetState& s) {
  json views = json::array(), px = json::array();
  for (const auto& o : s.views) views.push_back(view_json(o));
  for (const auto& p : s.px) px.push_back(point(p));
  return {{"name", s.name},
          {"tracked", s.tracked},
          {"lost_frames", s.lost_frames},
          {"um", point(s.um)},
          {"velocity_um_s", point(s.velocity_um_s)},
          {"angle_deg", s.angle_deg},
          {"size_um", json::array({s.size_um.width, s.size_um.height})},
          {"views", views},
          {"px", px}};
}

track::TargetState target_from(const json& j) {
  track::TargetState s;
  s.name = j.at("name").get<std::string>();
  s.tracked = j.at("tracked").get<bool>();
  s.lost_frames = j.at("lost_frames").get<int>();
  s.um = point(j.at("um"));
  s.velocity_um_s = point(j.at("velocity_um_s"));
  s.angle_deg = j.at("angle_deg").get<double>();
  s.size_um = {j.at("size_um").at(0).get<double>(), j.at("size_um").at(1).get<double>()};
  for (const json& v : j.at("views")) {
    track::ViewObservation o;
    o.expected = v.at("expected").get<bool>();
    o.found = v.at("found").get<bool>();
    o.used = v.at("used").get<bool>();
    o.px = point(v.at("px"));
    o.angle_deg = v.at("angle_deg").get<double>();
    o.score = v.at("score").get<double>();
    s.views.push_back(o);
  }
  for (const json& p : j.at("px")) s.px.push_back(point(p));
  return s;
}

}  // namespace

json track_frame_json(const track::TrackFrame& f) {
  json targets = json::array(), distances = json::array();
  for (const auto& t : f.targets) targets.push_back(target_json(t));
  for (const auto& d : f.distances) distances.push_back({{"a", d.a}, {"b", d.b}, {"um", d.um}, {"px", d.px}});
  return {{"track_t_s", f.t_s}, {"targets", targets}, {"distances", distances}};
}

track::TrackFrame track_frame_from_json(const json& j, const std::string& what) {
  try {
    track::TrackFrame f;
    f.t_s = j.at("track_t_s").get<double>();
    for (const json& t : j.at("targets")) f.targets.push_back(target_from(t));
    for (const json& d : j.at("distances")) {
      track::TargetDistance x;
      x.a = d.at("a").get<std::string>();
      x.b = d.at("b").get<std::string>();
      x.um = d.at("um").get<double>();
      x.px = d.at("px").get<std::vector<double>>();
      f.distances.push_back(x);
    }
    return f;
  } catch (const json::exception& e) {
    throw InputError(what + ": not a tracker result (" + e.what() + ")");
  }
}

}  // namespace multiscope::record
