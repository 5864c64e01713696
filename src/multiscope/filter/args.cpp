#include "multiscope/filter/args.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include "multiscope/common/error.h"

namespace multiscope::filter {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t at = s.find(sep, start);
    out.push_back(trim(s.substr(start, at == std::string::npos ? std::string::npos : at - start)));
    if (at == std::string::npos) return out;
    start = at + 1;
  }
}

StepArgs::StepArgs(std::string where, const std::string& text, const std::vector<std::string>& list_keys)
    : where_(std::move(where)) {
  if (trim(text).empty()) return;
  bool continuing = false;  // the last key takes list values
  for (const std::string& tok : split(text, ',')) {
    const auto eq = tok.find('=');
    if (eq == std::string::npos) {
      if (tok.empty()) fail("arguments", "empty argument in '" + text + "'");
      if (continuing) {
        values_.back().second += "," + tok;
      } else {
        words_.push_back(tok);
      }
      continue;
    }
    const std::string key = trim(tok.substr(0, eq)), value = trim(tok.substr(eq + 1));
    if (key.empty()) fail("arguments", "missing name before '=' in '" + tok + "'");
    if (value.empty()) fail(key, "missing value");
    if (has(key)) fail(key, "given twice");
    values_.emplace_back(key, value);
    continuing = false;
    for (const auto& k : list_keys) continuing = continuing || k == key;
  }
}

bool StepArgs::has(const std::string& key) const { return text(key).has_value(); }

std::optional<std::string> StepArgs::text(const std::string& key) const {
  for (const auto& [k, v] : values_)
    if (k == key) return v;
  return std::nullopt;
}

double StepArgs::parse_number(const std::string& arg, const std::string& value) const {
  double v = 0;
  const char* end = value.data() + value.size();
  const auto [p, ec] = std::from_chars(value.data(), end, v);
  if (ec != std::errc() || p != end || !std::isfinite(v)) fail(arg, "expected a number, got '" + value + "'");
  return v;
}

int StepArgs::parse_integer(const std::string& arg, const std::string& value) const {
  int v = 0;
  const char* end = value.data() + value.size();
  const auto [p, ec] = std::from_chars(value.data(), end, v);
  if (ec != std::errc() || p != end) fail(arg, "expected an integer, got '" + value + "'");
  return v;
}

namespace {
std::string num(double v) {
  std::ostringstream ss;
  ss << v;
  return ss.str();
}
}  // namespace

double StepArgs::number(const std::string& key, double def, double lo, double hi) const {
  const auto t = text(key);
  if (!t) return def;
  const double v = parse_number(key, *t);
  if (v < lo || v > hi) fail(key, "must be in [" + num(lo) + ", " + num(hi) + "], got " + *t);
  return v;
}

int StepArgs::integer(const std::string& key, int def, int lo, int hi) const {
  const auto t = text(key);
  if (!t) return def;
  const int v = parse_integer(key, *t);
  if (v < lo || v > hi) fail(key, "must be in [" + num(lo) + ", " + num(hi) + "], got " + *t);
  return v;
}

std::string StepArgs::choice(const std::string& key, const std::string& def,
                             const std::vector<std::string>& choices) const {
  const auto t = text(key);
  if (!t) return def;
  std::string list;
  for (const auto& c : choices) {
    if (c == *t) return c;
    list += (list.empty() ? "" : ", ") + c;
  }
  fail(key, "expected one of " + list + ", got '" + *t + "'");
}

void StepArgs::check_known(const std::vector<std::string>& known) const {
  for (const auto& [k, v] : values_) {
    bool ok = false;
    for (const auto& n : known) ok = ok || n == k;
    if (ok) continue;
    std::string list;
    for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
    fail(k, "unknown argument (known: " + (list.empty() ? std::string("none") : list) + ")");
  }
}

void StepArgs::fail(const std::string& arg, const std::string& what) const {
  throw InputError(where_ + ": " + arg + ": " + what);
}

}  // namespace multiscope::filter
