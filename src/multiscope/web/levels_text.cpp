#include "multiscope/web/levels_text.h"

#include <cmath>
#include <sstream>
#include <vector>

#include "multiscope/common/error.h"
#include "multiscope/filter/args.h"

namespace multiscope::web {

namespace {
// A step's name and the text after its ':', by the pipeline grammar's own
// splitting (filter/args.h): the text the node's Pipeline::parse accepted.
std::pair<std::string, std::string> name_and_args(const std::string& step) {
  const auto colon = step.find(':');
  if (colon == std::string::npos) return {filter::trim(step), ""};
  return {filter::trim(step.substr(0, colon)), step.substr(colon + 1)};
}

std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

std::optional<filter::Levels> levels_in_pipeline(const std::string& pipeline) {
  for (const std::string& step : filter::split(pipeline, '|')) {
    const auto [name, args] = name_and_args(step);
    if (name != "levels") continue;
    const filter::StepArgs a("levels", args);
    if (!a.has("black") && !a.has("white")) return std::nullopt;  // auto, or gain/offset
    filter::Levels l;
    l.black = a.number("black", 0, 0, 254);
    l.white = a.number("white", 255, 0, 255);
    if (l.white == 0) l.white = 255;  // the paper's frame grabber: white reference 0 = none
    return l;
  }
  return std::nullopt;
}

std::string with_levels(const std::string& pipeline, const filter::Levels& levels) {
  if (!(levels.black >= 0 && levels.black < levels.white && levels.white <= 255) || !std::isfinite(levels.black))
    throw InputError("levels: need 0 <= black < white <= 255 (got black " + number_text(levels.black) + ", white " +
                     number_text(levels.white) + ")");
  const std::string step = "levels:black=" + number_text(levels.black) + ",white=" + number_text(levels.white);
  std::vector<std::string> steps =
      filter::trim(pipeline).empty() ? std::vector<std::string>{} : filter::split(pipeline, '|');
  bool replaced = false;
  for (std::string& s : steps)
    if (!replaced && name_and_args(s).first == "levels") s = step, replaced = true;
  if (!replaced) steps.insert(steps.begin(), step);
  std::string out;
  for (const std::string& s : steps) {
    if (s.empty()) continue;
    out += (out.empty() ? "" : "|") + s;
  }
  return out;
}

}  // namespace multiscope::web
