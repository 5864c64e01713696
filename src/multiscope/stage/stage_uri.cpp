#include "multiscope/stage/stage_uri.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include "multiscope/common/error.h"

namespace multiscope::stage {

namespace {

class UriError {
 public:
  explicit UriError(std::string text) : text_(std::move(text)) {}
  [[noreturn]] void operator()(const std::string& why) const { throw InputError("stage URI '" + text_ + "': " + why); }

 private:
  std::string text_;
};

bool parse_double(const std::string& s, double& out) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s[0]))) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

bool parse_int(const std::string& s, long lo, long hi, long& out) {
  if (s.empty() || s.size() > 9) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  out = std::strtol(s.c_str(), nullptr, 10);
  return out >= lo && out <= hi;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string::size_type start = 0;
  while (true) {
    const auto at = s.find(sep, start);
    out.push_back(s.substr(start, at == std::string::npos ? std::string::npos : at - start));
    if (at == std::string::npos) return out;
    start = at + 1;
  }
}

void parse_tcp(const std::string& authority, StageDriver driver, PortAddress& p, const UriError& fail) {
  p.kind = PortAddress::Kind::tcp;
  std::string host = authority, port;
  if (!authority.empty() && authority[0] == '[') {  // [IPv6]:port
    const auto close = authority.find(']');
    if (close == std::string::npos) fail("'" + authority + "': an IPv6 address needs its closing ']'");
    host = authority.substr(1, close - 1);
    const std::string rest = authority.substr(close + 1);
    if (!rest.empty() && rest[0] != ':') fail("'" + rest + "' after the IPv6 address is not :PORT");
    if (!rest.empty()) port = rest.substr(1);
  } else if (const auto colon = authority.rfind(':'); colon != std::string::npos) {
    host = authority.substr(0, colon);
    port = authority.substr(colon + 1);
    if (port.empty()) fail("the port after '" + host + ":' is missing");
  }
  if (host.empty()) fail("tcp:// needs a host");
  for (char c : host)
    if (std::isspace(static_cast<unsigned char>(c)) || c == '/' || c == '?' || c == '&')
      fail("host '" + host + "' has a character a host name cannot have");
  p.host = host;
  if (port.empty()) {
    if (driver == StageDriver::zaber) fail("zaber:tcp:// needs a port (zaber:tcp://HOST:PORT)");
    p.port = 50000;  // PI's default
    return;
  }
  long n = 0;
  if (!parse_int(port, 1, 65535, n)) fail("port '" + port + "' is not a number 1..65535");
  p.port = int(n);
}

std::vector<ControllerAxis> parse_axes(const std::string& v, StageDriver driver, const UriError& fail) {
  const std::vector<std::string> parts = split(v, ',');
  if (parts.size() < 1 || parts.size() > 3) fail("axes=" + v + ": expected one to three axes (x,y[,z])");
  std::vector<ControllerAxis> axes;
  std::set<std::string> seen;
  const char* names[] = {"x", "y", "z"};
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& a = parts[i];
    ControllerAxis ax;
    if (driver == StageDriver::pi_gcs) {
      if (a.empty() || a.size() > 16) fail("axes=" + v + ": the " + names[i] + " axis id is empty or too long");
      for (char c : a)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-')
          fail("axes=" + v + ": '" + a + "' is not a PI axis id (letters, digits, '_', '-')");
      ax.pi_id = a;
    } else {
      const auto colon = a.find(':');
      long d = 0, n = 1;
      const std::string dev = a.substr(0, colon);
      if (!parse_int(dev, 1, 99, d) || (colon != std::string::npos && !parse_int(a.substr(colon + 1), 1, 9, n)))
        fail("axes=" + v + ": '" + a + "' is not DEVICE[:AXIS] (device 1..99, axis 1..9)");
      ax.zaber_device = int(d), ax.zaber_axis = int(n);
    }
    if (!seen.insert(ax.describe()).second) fail("axes=" + v + ": axis " + ax.describe() + " is named twice");
    axes.push_back(ax);
  }
  return axes;
}

double positive(const std::string& k, const std::string& v, double lo, double hi, const UriError& fail) {
  double d = 0;
  if (!parse_double(v, d) || !(d >= lo && d <= hi))
    fail(k + "=" + v + ": expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return d;
}

void parse_option(const std::string& k, const std::string& v, StageUri& u, const UriError& fail) {
  const bool serial = u.port.kind == PortAddress::Kind::serial, pi = u.driver == StageDriver::pi_gcs;
  if (k == "baud") {
    long b = 0;
    if (!serial) fail("baud applies to serial ports only");
    if (!parse_int(v, 300, 4000000, b)) fail("baud=" + v + ": expected a baud rate 300..4000000");
    u.port.baud = int(b);
  } else if (k == "axes") {
    u.axes = parse_axes(v, u.driver, fail);
  } else if (k == "um_per_step") {
    if (pi) fail("um_per_step applies to zaber (PI works in controller units: um_per_unit)");
    u.um_per_step = positive(k, v, 1e-6, 1e4, fail);
  } else if (k == "um_per_unit") {
    if (!pi) fail("um_per_unit applies to pi-gcs (Zaber works in microsteps: um_per_step)");
    u.um_per_unit = positive(k, v, 1e-6, 1e9, fail);
  } else if (k == "origin_um") {
    const auto parts = split(v, ',');
    if (parts.size() < 2 || parts.size() > 3) fail("origin_um=" + v + ": expected X,Y[,Z] in um");
    for (size_t i = 0; i < parts.size(); ++i)
      if (!parse_double(parts[i], u.origin_um[i])) fail("origin_um=" + v + ": '" + parts[i] + "' is not a number");
  } else if (k == "timeout_s") {
    u.reply_timeout_s = positive(k, v, 0.01, 60, fail);
  } else if (k == "margin_s") {
    u.move_margin_s = positive(k, v, 0, 600, fail);
  } else {
    fail("unknown option '" + k + "' (baud, axes, um_per_step, um_per_unit, origin_um, timeout_s, margin_s)");
  }
}

}  // namespace

std::string PortAddress::describe() const {
  if (kind == Kind::serial) return "serial://" + device;
  const bool v6 = host.find(':') != std::string::npos;
  return "tcp://" + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

std::string ControllerAxis::describe() const {
  if (!pi_id.empty()) return pi_id;
  return "device " + std::to_string(zaber_device) + " axis " + std::to_string(zaber_axis);
}

std::string StageUri::driver_name() const {
  switch (driver) {
    case StageDriver::simulated:
      return "sim";
    case StageDriver::pi_gcs:
      return "pi-gcs";
    case StageDriver::zaber:
      return "zaber";
  }
  return "unknown";
}

StageUri parse_stage_uri(const std::string& text) {
  const UriError fail(text);
  StageUri u;
  u.text = text;
  if (text == "sim") return u;
  if (text.rfind("sim", 0) == 0 && (text.size() == 3 || text[3] == '?' || text[3] == ':'))
    fail("sim takes no port and no options");
  const auto colon = text.find(':');
  const std::string name = text.substr(0, colon);
  if (name == "pi-gcs")
    u.driver = StageDriver::pi_gcs;
  else if (name == "zaber")
    u.driver = StageDriver::zaber;
  else
    fail("unknown driver '" + name + "' (use sim, pi-gcs:... or zaber:...)");
  if (colon == std::string::npos)
    fail(name + " needs a port: " + name + ":tcp://HOST:PORT or " + name + ":serial:///dev/...");
  std::string rest = text.substr(colon + 1);
  std::string query;
  if (const auto q = rest.find('?'); q != std::string::npos) query = rest.substr(q + 1), rest = rest.substr(0, q);
  if (rest.rfind("tcp://", 0) == 0) {
    parse_tcp(rest.substr(6), u.driver, u.port, fail);
  } else if (rest.rfind("serial://", 0) == 0) {
    u.port.kind = PortAddress::Kind::serial;
    u.port.device = rest.substr(9);
    if (u.port.device.empty() || u.port.device[0] != '/')
      fail("serial:// needs an absolute device path (serial:///dev/ttyUSB0)");
  } else {
    fail("'" + rest + "' is not tcp://HOST[:PORT] or serial:///dev/PATH");
  }
  std::set<std::string> given;
  if (!query.empty())
    for (const std::string& kv : split(query, '&')) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) fail("option '" + kv + "' is not KEY=VALUE");
      const std::string k = kv.substr(0, eq);
      if (!given.insert(k).second) fail("option '" + k + "' is given twice");
      parse_option(k, kv.substr(eq + 1), u, fail);
    }
  if (u.driver == StageDriver::zaber && u.um_per_step == 0)
    fail("zaber needs um_per_step= (the device's microstep size in um, from its datasheet)");
  return u;
}

}  // namespace multiscope::stage
