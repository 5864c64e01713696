#include "multiscope/web/levels_text.h"

#include <cmath>
#include <sstream>
#include <vector>

#include "multiscope/common/error.h"

namespace multiscope::web {

namespace {
std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, sep)) out.push_back(part);
  return out;
}

bool is_levels_step(const std::string& step) { return step == "levels" || step.rfind("levels:", 0) == 0; }

std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

std::optional<filter::Levels> levels_in_pipeline(const std::string& pipeline) {
  for (const std::string& step : split(pipeline, '|')) {
    if (!is_levels_step(step)) continue;
    if (step == "levels") return std::nullopt;
    filter::Levels l;
    bool fixed = false;
    for (const std::string& arg : split(step.substr(7), ',')) {
      const auto eq = arg.find('=');
      if (eq == std::string::npos) {
        if (arg == "auto") return std::nullopt;
        continue;
      }
      const std::string key = arg.substr(0, eq);
      const double value = std::atof(arg.c_str() + eq + 1);
      if (key == "black") l.black = value, fixed = true;
      if (key == "white") l.white = value == 0 ? 255 : value, fixed = true;
    }
    return fixed ? std::optional<filter::Levels>(l) : std::nullopt;
  }
  return std::nullopt;
}

std::string with_levels(const std::string& pipeline, const filter::Levels& levels) {
  if (!(levels.black >= 0 && levels.black < levels.white && levels.white <= 255) || !std::isfinite(levels.black))
    throw InputError("levels: need 0 <= black < white <= 255 (got black " + number_text(levels.black) + ", white " +
                     number_text(levels.white) + ")");
  const std::string step = "levels:black=" + number_text(levels.black) + ",white=" + number_text(levels.white);
  std::vector<std::string> steps = split(pipeline, '|');
  bool replaced = false;
  for (std::string& s : steps)
    if (!replaced && is_levels_step(s)) s = step, replaced = true;
  if (!replaced) steps.insert(steps.begin(), step);
  std::string out;
  for (const std::string& s : steps) {
    if (s.empty()) continue;
    out += (out.empty() ? "" : "|") + s;
  }
  return out;
}

}  // namespace multiscope::web
