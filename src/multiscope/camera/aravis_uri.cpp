#include "multiscope/camera/aravis_uri.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <set>

#include "multiscope/common/error.h"

namespace multiscope::camera {

namespace {

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

struct Parser {
  const std::string& uri;

  [[noreturn]] void fail(const std::string& what) const { throw InputError(uri + ": " + what); }

  long integer(const std::string& key, const std::string& value, long min, long max) const {
    long v = 0;
    const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (value.empty() || ec != std::errc() || end != value.data() + value.size())
      fail(key + "=" + value + ": not an integer");
    if (v < min || v > max)
      fail(key + "=" + value + ": must be within " + std::to_string(min) + ".." + std::to_string(max));
    return v;
  }

  double number(const std::string& key, const std::string& value, bool positive) const {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (value.empty() || used != value.size() || !std::isfinite(v)) fail(key + "=" + value + ": not a number");
    if (positive ? !(v > 0) : v < 0) fail(key + "=" + value + ": must be " + (positive ? "positive" : "0 or more"));
    return v;
  }

  void option(AravisOptions& o, const std::string& key, const std::string& value) const {
    if (key == "width")
      o.width_px = int(integer(key, value, 1, 1 << 16));
    else if (key == "height")
      o.height_px = int(integer(key, value, 1, 1 << 16));
    else if (key == "offset_x")
      o.offset_x_px = int(integer(key, value, 0, 1 << 16));
    else if (key == "offset_y")
      o.offset_y_px = int(integer(key, value, 0, 1 << 16));
    else if (key == "pixel_format") {
      if (value.empty()) fail("pixel_format: empty");
      o.pixel_format = value;
    } else if (key == "exposure_us")
      o.exposure_us = number(key, value, true);
    else if (key == "gain")
      o.gain = number(key, value, false);
    else if (key == "fps")
      o.fps = number(key, value, true);
    else if (key == "trigger") {
      if (value == "off")
        o.trigger = Trigger::off;
      else if (value == "software")
        o.trigger = Trigger::software;
      else if (value == "line0")
        o.trigger = Trigger::line0;
      else
        fail("trigger=" + value + ": use off, software or line0");
    } else if (key == "packet_size") {
      o.packet_size = value == "auto" ? 0 : int(integer(key, value, 576, 65535));
    } else if (key == "timeout_s")
      o.timeout_s = number(key, value, true);
    else if (key == "buffers")
      o.buffers = int(integer(key, value, 2, 256));
    else
      fail("unknown option '" + key + "' (options: " + joined(aravis_option_names()) +
           "; GenICam features start with a capital letter)");
  }
};

}  // namespace

const std::vector<std::string>& aravis_option_names() {
  static const std::vector<std::string> names = {"width",        "height",      "offset_x",  "offset_y",
                                                 "pixel_format", "exposure_us", "gain",      "fps",
                                                 "trigger",      "packet_size", "timeout_s", "buffers"};
  return names;
}

AravisOptions parse_aravis_uri(const std::string& uri) {
  const Parser p{uri};
  if (uri.rfind("aravis:", 0) != 0) p.fail("not an aravis: source");
  const std::string rest = uri.substr(7);
  const size_t q = rest.find('?');
  AravisOptions o;
  o.device_id = rest.substr(0, q);
  if (o.device_id.empty()) p.fail("no device id (aravis:DEVICE_ID; `multiscope camera list` shows them)");
  if (q == std::string::npos) return o;
  std::set<std::string> seen;
  size_t at = q + 1;
  while (at <= rest.size()) {
    const size_t amp = std::min(rest.find('&', at), rest.size());
    const std::string item = rest.substr(at, amp - at);
    at = amp + 1;
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) p.fail("'" + item + "': expected option=value");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    if (!seen.insert(key).second) p.fail(key + ": given twice");
    if (std::isupper(static_cast<unsigned char>(key[0]))) {
      if (value.empty()) p.fail(key + ": no value");
      o.features.emplace_back(key, value);
    } else {
      p.option(o, key, value);
    }
  }
  return o;
}

}  // namespace multiscope::camera
