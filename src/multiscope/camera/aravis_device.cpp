#include "multiscope/camera/aravis_device.h"

#include <charconv>
#include <cmath>
#include <vector>

#include "multiscope/camera/pixel_format.h"
#include "multiscope/common/error.h"

namespace multiscope::camera::aravis {

namespace {

// What the user asked for that the camera lacks or refuses as a value; the
// rest (timeouts, transfer and protocol errors, a device's refusal) is the
// device's failure.
bool is_input_error(const GError* e) {
  if (e->domain == ARV_GC_ERROR) return true;
  if (e->domain != ARV_DEVICE_ERROR) return false;
  return e->code == ARV_DEVICE_ERROR_WRONG_FEATURE || e->code == ARV_DEVICE_ERROR_FEATURE_NOT_FOUND ||
         e->code == ARV_DEVICE_ERROR_NOT_FOUND || e->code == ARV_DEVICE_ERROR_INVALID_PARAMETER;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

[[noreturn]] void bad(const std::string& who, const std::string& what) { throw InputError(who + ": " + what); }

ArvGcNode* feature(ArvDevice* d, const std::string& name) { return arv_device_get_feature(d, name.c_str()); }

std::string first_of(ArvDevice* d, std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (feature(d, n)) return n;
  return "";
}

std::vector<std::string> enum_entries(ArvDevice* d, const std::string& name, const std::string& who) {
  GError* e = nullptr;
  guint n = 0;
  const char** entries = arv_device_dup_available_enumeration_feature_values_as_strings(d, name.c_str(), &n, &e);
  throw_if(e, who + ": " + name);
  std::vector<std::string> out;
  for (guint i = 0; i < n; ++i) out.emplace_back(entries[i]);
  g_free(entries);
  return out;
}

void set_enum(ArvDevice* d, const std::string& who, const std::string& name, const std::string& value) {
  const std::vector<std::string> entries = enum_entries(d, name, who);
  bool found = false;
  for (const std::string& x : entries) found = found || x == value;
  if (!found) bad(who, name + " has no entry '" + value + "' (it has: " + joined(entries) + ")");
  GError* e = nullptr;
  arv_device_set_string_feature_value(d, name.c_str(), value.c_str(), &e);
  throw_if(e, who + ": setting " + name + "=" + value);
}

void set_integer(ArvDevice* d, const std::string& who, const std::string& name, gint64 v) {
  GError* e = nullptr;
  gint64 lo = 0, hi = 0;
  arv_device_get_integer_feature_bounds(d, name.c_str(), &lo, &hi, &e);
  throw_if(e, who + ": " + name);
  if (v < lo || v > hi)
    bad(who,
        name + " " + std::to_string(v) + " is outside its range " + std::to_string(lo) + ".." + std::to_string(hi));
  const gint64 inc = arv_device_get_integer_feature_increment(d, name.c_str(), &e);
  throw_if(e, who + ": " + name);
  if (inc > 1 && (v - lo) % inc != 0)
    bad(who, name + " " + std::to_string(v) + " must be " + std::to_string(lo) + " plus a multiple of " +
                 std::to_string(inc));
  arv_device_set_integer_feature_value(d, name.c_str(), v, &e);
  throw_if(e, who + ": setting " + name + "=" + std::to_string(v));
}

void set_number(ArvDevice* d, const std::string& who, const std::string& name, double v) {
  ArvGcNode* n = feature(d, name);
  if (n && ARV_IS_GC_FLOAT(n)) {
    GError* e = nullptr;
    double lo = 0, hi = 0;
    arv_device_get_float_feature_bounds(d, name.c_str(), &lo, &hi, &e);
    throw_if(e, who + ": " + name);
    if (v < lo || v > hi) bad(who, name + " " + num(v) + " is outside its range " + num(lo) + ".." + num(hi));
    arv_device_set_float_feature_value(d, name.c_str(), v, &e);
    throw_if(e, who + ": setting " + name + "=" + num(v));
  } else if (n && ARV_IS_GC_INTEGER(n) && !ARV_IS_GC_ENUMERATION(n)) {
    if (v != std::floor(v)) bad(who, name + " takes whole numbers, not " + num(v));
    set_integer(d, who, name, gint64(v));
  } else {
    bad(who, name + " is not a number feature");
  }
}

// A GenICam feature from the URI, by its type; every value parsed strictly.
void set_feature(ArvDevice* d, const std::string& who, const std::string& name, const std::string& value) {
  ArvGcNode* n = feature(d, name);
  if (!n) bad(who, "the camera has no feature '" + name + "'");
  GError* e = nullptr;
  const gboolean available = arv_device_is_feature_available(d, name.c_str(), &e);
  throw_if(e, who + ": " + name);
  if (!available) bad(who, "feature '" + name + "' is not available now (another setting disables it)");
  if (ARV_IS_GC_ENUMERATION(n)) return set_enum(d, who, name, value);
  if (ARV_IS_GC_BOOLEAN(n)) {
    if (value != "true" && value != "false" && value != "1" && value != "0")
      bad(who, name + "=" + value + ": a boolean takes true, false, 1 or 0");
    arv_device_set_boolean_feature_value(d, name.c_str(), value == "true" || value == "1", &e);
    return throw_if(e, who + ": setting " + name + "=" + value);
  }
  if (ARV_IS_GC_COMMAND(n)) bad(who, "'" + name + "' is a command, not a setting");
  if (ARV_IS_GC_INTEGER(n)) {
    gint64 v = 0;
    const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (ec != std::errc() || end != value.data() + value.size()) bad(who, name + "=" + value + ": not an integer");
    return set_integer(d, who, name, v);
  }
  if (ARV_IS_GC_FLOAT(n)) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != value.size() || !std::isfinite(v)) bad(who, name + "=" + value + ": not a number");
    return set_number(d, who, name, v);
  }
  if (ARV_IS_GC_STRING(n)) {
    arv_device_set_string_feature_value(d, name.c_str(), value.c_str(), &e);
    return throw_if(e, who + ": setting " + name + "=" + value);
  }
  bad(who, "'" + name + "' cannot be set (it is a category or a register block)");
}

void set_region(ArvDevice* d, const AravisOptions& o, const std::string& who) {
  // Offsets to 0 first: a larger width may not fit beside the old offset.
  if (o.width_px && feature(d, "OffsetX")) set_integer(d, who, "OffsetX", 0);
  if (o.height_px && feature(d, "OffsetY")) set_integer(d, who, "OffsetY", 0);
  if (o.width_px) set_integer(d, who, "Width", *o.width_px);
  if (o.height_px) set_integer(d, who, "Height", *o.height_px);
  for (const auto& [given, name] : {std::pair{o.offset_x_px, "OffsetX"}, std::pair{o.offset_y_px, "OffsetY"}}) {
    if (!given) continue;
    if (!feature(d, name)) bad(who, std::string("the camera has no feature '") + name + "' (no region offset)");
    set_integer(d, who, name, *given);
  }
  // Some cameras bound an offset by the sensor alone: the region must fit.
  const char* axes[][3] = {{"OffsetX", "Width", "SensorWidth"}, {"OffsetY", "Height", "SensorHeight"}};
  for (const auto& [offset, size, sensor] : axes) {
    if (!feature(d, offset) || !feature(d, size) || !feature(d, sensor)) continue;
    GError* e = nullptr;
    const gint64 o0 = arv_device_get_integer_feature_value(d, offset, &e);
    const gint64 s0 = e ? 0 : arv_device_get_integer_feature_value(d, size, &e);
    const gint64 max = e ? 0 : arv_device_get_integer_feature_value(d, sensor, &e);
    throw_if(e, who + ": region");
    if (o0 + s0 > max)
      bad(who, std::string(offset) + " " + std::to_string(o0) + " + " + size + " " + std::to_string(s0) +
                   " is beyond the sensor's " + std::to_string(max) + " px");
  }
}

void set_pixel_format(ArvDevice* d, const AravisOptions& o, const std::string& who) {
  if (o.pixel_format) {
    if (!is_grey8_convertible(*o.pixel_format))
      bad(who, "pixel_format=" + *o.pixel_format + ": multiscope converts " + joined(grey8_pixel_formats()));
    set_enum(d, who, "PixelFormat", *o.pixel_format);
  }
  GError* e = nullptr;
  const char* current = arv_device_get_string_feature_value(d, "PixelFormat", &e);
  throw_if(e, who + ": PixelFormat");
  if (current && is_grey8_convertible(current)) return;
  std::vector<std::string> usable;
  for (const std::string& f : enum_entries(d, "PixelFormat", who))
    if (is_grey8_convertible(f)) usable.push_back(f);
  bad(who, "its pixel format " + std::string(current ? current : "?") +
               " is not one multiscope converts; give pixel_format= one of: " + joined(usable));
}

// Exposure, gain and frame rate through the feature this camera names them by.
void set_levels(ArvDevice* d, const AravisOptions& o, const std::string& who) {
  struct Level {
    const std::optional<double>& value;
    std::string feature;
    const char *what, *looked_for, *auto_feature;
    bool rate;
  };
  const Level levels[] = {
      {o.exposure_us, exposure_feature(d), "exposure", "ExposureTime, ExposureTimeAbs", "ExposureAuto", false},
      {o.gain, gain_feature(d), "gain", "Gain, GainRaw, GainAbs", "GainAuto", false},
      {o.fps, frame_rate_feature(d), "frame rate", "AcquisitionFrameRate, AcquisitionFrameRateAbs", "", true},
  };
  for (const Level& l : levels) {
    if (!l.value) continue;
    if (l.feature.empty())
      bad(who, std::string("the camera has no ") + l.what + " feature (looked for " + l.looked_for + ")");
    // An automatic setting would override (or refuse) the value.
    if (*l.auto_feature && feature(d, l.auto_feature) && ARV_IS_GC_ENUMERATION(feature(d, l.auto_feature)))
      set_enum(d, who, l.auto_feature, "Off");
    if (l.rate)
      for (const char* enable : {"AcquisitionFrameRateEnable", "AcquisitionFrameRateEnabled"})
        if (feature(d, enable) && ARV_IS_GC_BOOLEAN(feature(d, enable)) &&
            arv_device_is_feature_available(d, enable, nullptr))
          set_feature(d, who, enable, "true");
    set_number(d, who, l.feature, *l.value);
  }
}

void set_trigger(ArvCamera* c, const AravisOptions& o, const std::string& who) {
  ArvDevice* d = arv_camera_get_device(c);
  GError* e = nullptr;
  if (feature(d, "TriggerMode")) {
    arv_camera_clear_triggers(c, &e);  // every selector's TriggerMode off
    throw_if(e, who + ": clearing the triggers");
  }
  if (o.trigger == Trigger::off) return;
  const std::string source = o.trigger == Trigger::software ? "Software" : "Line0";
  for (const char* f : {"TriggerMode", "TriggerSource"})
    if (!feature(d, f))
      bad(who, std::string("trigger=") + (o.trigger == Trigger::software ? "software" : "line0") +
                   ": the camera has no feature '" + f + "'");
  if (o.trigger == Trigger::software && !feature(d, "TriggerSoftware"))
    bad(who, "trigger=software: the camera has no feature 'TriggerSoftware'");
  const std::vector<std::string> sources = enum_entries(d, "TriggerSource", who);
  bool found = false;
  for (const std::string& s : sources) found = found || s == source;
  if (!found) bad(who, "TriggerSource has no entry '" + source + "' (it has: " + joined(sources) + ")");
  arv_camera_set_trigger(c, source.c_str(), &e);
  throw_if(e, who + ": setting the trigger to " + source);
}

void set_packet_size(ArvCamera* c, const AravisOptions& o, const std::string& who) {
  GError* e = nullptr;
  if (!arv_camera_is_gv_device(c)) {
    if (o.packet_size) bad(who, "packet_size: not a GigE Vision camera");
    return;
  }
  if (o.packet_size == 0) {
    arv_camera_gv_auto_packet_size(c, &e);
    return throw_if(e, who + ": negotiating the packet size");
  }
  // Explicit sizes stay as given; the default may still be adjusted when
  // the stream finds it does not pass.
  if (o.packet_size) arv_camera_gv_set_packet_size_adjustment(c, ARV_GV_PACKET_SIZE_ADJUSTMENT_NEVER);
  set_integer(arv_camera_get_device(c), who, "GevSCPSPacketSize", o.packet_size.value_or(1500));
}

double number_value(ArvDevice* d, const std::string& name, const std::string& who) {
  GError* e = nullptr;
  ArvGcNode* n = feature(d, name);
  const double v = n && ARV_IS_GC_FLOAT(n) ? arv_device_get_float_feature_value(d, name.c_str(), &e)
                                           : double(arv_device_get_integer_feature_value(d, name.c_str(), &e));
  throw_if(e, who + ": " + name);
  return v;
}

std::pair<double, double> number_bounds(ArvDevice* d, const std::string& name, const std::string& who) {
  GError* e = nullptr;
  ArvGcNode* n = feature(d, name);
  double lo = 0, hi = 0;
  if (n && ARV_IS_GC_FLOAT(n)) {
    arv_device_get_float_feature_bounds(d, name.c_str(), &lo, &hi, &e);
  } else {
    gint64 ilo = 0, ihi = 0;
    arv_device_get_integer_feature_bounds(d, name.c_str(), &ilo, &ihi, &e);
    lo = double(ilo), hi = double(ihi);
  }
  throw_if(e, who + ": " + name);
  return {lo, hi};
}

}  // namespace

void throw_if(GError* e, const std::string& what) {
  if (!e) return;
  const std::string msg = what + ": " + (e->message ? e->message : "unknown error");
  const bool input = is_input_error(e);
  g_error_free(e);
  if (input) throw InputError(msg);
  throw RuntimeFailure(msg);
}

GPtr<ArvCamera> open_camera(const std::string& device_id) {
  GError* e = nullptr;
  ArvCamera* c = arv_camera_new(device_id.c_str(), &e);
  if (!c) {
    const bool missing = e && e->domain == ARV_DEVICE_ERROR && e->code == ARV_DEVICE_ERROR_NOT_FOUND;
    const std::string why = e && e->message ? e->message : "unknown error";
    if (e) g_error_free(e);
    if (missing)
      throw InputError("aravis:" + device_id + ": no camera has this id (`multiscope camera list` shows them)");
    throw RuntimeFailure("aravis:" + device_id + ": the camera is there but cannot be opened: " + why);
  }
  // Values out of range and writes to read-only features become errors
  // rather than being passed on or clamped by the device.
  arv_camera_set_range_check_policy(c, ARV_RANGE_CHECK_POLICY_ENABLE);
  arv_camera_set_access_check_policy(c, ARV_ACCESS_CHECK_POLICY_ENABLE);
  return GPtr<ArvCamera>(c);
}

std::string camera_name(ArvCamera* c, const std::string& device_id) {
  const char* vendor = arv_camera_get_vendor_name(c, nullptr);
  const char* model = arv_camera_get_model_name(c, nullptr);
  return "aravis:" + device_id + " (" + (vendor ? vendor : "?") + " " + (model ? model : "?") + ")";
}

void configure(ArvCamera* c, const AravisOptions& o, const std::string& who) {
  ArvDevice* d = arv_camera_get_device(c);
  set_region(d, o, who);
  set_pixel_format(d, o, who);
  set_levels(d, o, who);
  set_trigger(c, o, who);
  GError* e = nullptr;
  arv_camera_set_acquisition_mode(c, ARV_ACQUISITION_MODE_CONTINUOUS, &e);
  throw_if(e, who + ": AcquisitionMode");
  set_packet_size(c, o, who);
  for (const auto& [name, value] : o.features) set_feature(d, who, name, value);
}

SourceInfo read_info(ArvCamera* c, const std::string& device_id) {
  ArvDevice* d = arv_camera_get_device(c);
  const std::string who = "aravis:" + device_id;
  SourceInfo i;
  i.kind = "aravis";
  i.id = device_id;
  const char* vendor = arv_camera_get_vendor_name(c, nullptr);
  const char* model = arv_camera_get_model_name(c, nullptr);
  i.model = std::string(vendor ? vendor : "?") + " " + (model ? model : "?");
  GError* e = nullptr;
  gint x = 0, y = 0, w = 0, h = 0;
  arv_camera_get_region(c, &x, &y, &w, &h, &e);
  throw_if(e, who + ": region");
  i.size_px = {w, h};
  const char* pf = arv_device_get_string_feature_value(d, "PixelFormat", &e);
  throw_if(e, who + ": PixelFormat");
  i.pixel_format = pf ? pf : "";
  if (const std::string f = frame_rate_feature(d); !f.empty()) i.frame_rate_hz = number_value(d, f, who);
  if (const std::string f = exposure_feature(d); !f.empty()) {
    i.exposure_us = number_value(d, f, who);
    i.exposure_us_range = number_bounds(d, f, who);
  }
  if (const std::string f = gain_feature(d); !f.empty()) {
    i.gain = number_value(d, f, who);
    i.gain_range = number_bounds(d, f, who);
  }
  return i;
}

std::string exposure_feature(ArvDevice* d) { return first_of(d, {"ExposureTime", "ExposureTimeAbs"}); }
std::string gain_feature(ArvDevice* d) { return first_of(d, {"Gain", "GainRaw", "GainAbs"}); }
std::string frame_rate_feature(ArvDevice* d) {
  return first_of(d, {"AcquisitionFrameRate", "AcquisitionFrameRateAbs"});
}

}  // namespace multiscope::camera::aravis
