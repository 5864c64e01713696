#include "multiscope/filter/steps.h"

#include <memory>

#include "multiscope/common/error.h"
#include "multiscope/filter/args.h"
#include "multiscope/filter/binarize.h"
#include "multiscope/filter/convolve.h"
#include "multiscope/filter/edges.h"
#include "multiscope/filter/histogram.h"
#include "multiscope/filter/levels.h"
#include "multiscope/filter/morphology.h"
#include "multiscope/filter/rank.h"
#include "multiscope/image/grey.h"

namespace multiscope::filter {

namespace {
using Run = std::function<cv::Mat(const cv::Mat&, StepReport&)>;

// At most one bare word, from `allowed` (any word when allowed is empty and
// `any` is set: the caller reads it).
std::string one_word(const StepArgs& a, const std::vector<std::string>& allowed, bool any = false) {
  if (a.words().size() > 1) a.fail("'" + a.words()[1] + "'", "only one bare word is allowed here");
  if (a.words().empty()) return {};
  const std::string& w = a.words()[0];
  if (any) return w;
  for (const auto& c : allowed)
    if (c == w) return w;
  std::string list;
  for (const auto& c : allowed) list += (list.empty() ? "" : ", ") + c;
  a.fail("'" + w + "'", "unknown word (expected " + (list.empty() ? std::string("no bare word") : list) + ")");
}

void no_words(const StepArgs& a) {
  if (!a.words().empty()) a.fail("'" + a.words()[0] + "'", "unknown word (this step takes key=value arguments only)");
}

// "5" or "7x3" (width x height).
cv::Size parse_size(const StepArgs& a, const std::string& arg, const std::string& v) {
  const auto x = v.find('x');
  const int w = a.parse_integer(arg, x == std::string::npos ? v : v.substr(0, x));
  const int h = x == std::string::npos ? w : a.parse_integer(arg, v.substr(x + 1));
  if (w < 1 || h < 1 || w % 2 == 0 || h % 2 == 0 || w > 255 || h > 255)
    a.fail(arg, "must be odd, 1..255 (N or WxH), got '" + v + "'");
  return {w, h};
}

Run levels_step(const StepArgs& a) {
  a.check_known({"black", "white", "gain", "offset", "low", "high"});
  const std::string w = one_word(a, {"auto"});
  const bool refs = a.has("black") || a.has("white"), gain = a.has("gain") || a.has("offset");
  const bool autom = !w.empty() || a.has("low") || a.has("high");
  if (int(refs) + int(gain) + int(autom) > 1)
    a.fail(refs ? (a.has("black") ? "black" : "white") : "gain",
           "give black/white, or gain/offset, or auto (low/high), not several");
  if (refs) {
    Levels l;
    l.black = a.number("black", 0, 0, 254);
    l.white = a.number("white", 255, 0, 255);
    if (l.white == 0) l.white = 255;  // the paper's frame grabber: white reference 0 = none
    if (l.white <= l.black) a.fail("white", "must be greater than black (0 means no white reference, i.e. 255)");
    return [l](const cv::Mat& in, StepReport&) { return apply_levels(in, l); };
  }
  if (gain) {
    const double g = a.number("gain", 1.0, 1e-3, 1e3), off = a.number("offset", 0.0, -255, 255);
    const Levels l = levels_from_gain(g, off);
    return [l](const cv::Mat& in, StepReport&) { return apply_levels(in, l); };
  }
  AutoLevelsOptions o;
  o.low_percent = a.number("low", o.low_percent, 0, 100);
  o.high_percent = a.number("high", o.high_percent, 0, 100);
  if (o.high_percent <= o.low_percent) a.fail("high", "must be greater than low");
  return [o](const cv::Mat& in, StepReport&) { return apply_levels(in, auto_levels(compute_histogram(in), o)); };
}

Run equalize_step(const StepArgs& a) {
  a.check_known({});
  no_words(a);
  return [](const cv::Mat& in, StepReport&) { return equalize(in); };
}

Run notch_step(const StepArgs& a, const std::string& args, FftPlanning planning) {
  auto f = std::make_shared<NotchFilter>(parse_notch_args(args, a.where()), FftBackend::fftw, planning);
  return [f](const cv::Mat& in, StepReport& r) { return f->apply(in, &r.peaks); };
}

StructuringElement element_args(const StepArgs& a) {
  a.check_known({"size", "shape"});
  StructuringElement e;
  const std::string w = one_word(a, {}, true);
  if (!w.empty() && a.has("size")) a.fail("size", "given twice (bare and as size=)");
  if (!w.empty()) e.size_px = parse_size(a, "size", w);
  if (auto s = a.text("size")) e.size_px = parse_size(a, "size", *s);
  const std::string shape = a.choice("shape", "rect", {"rect", "cross", "ellipse"});
  e.shape = shape == "rect" ? ElementShape::rect : shape == "cross" ? ElementShape::cross : ElementShape::ellipse;
  return e;
}

Run morphology_step(const std::string& name, const StepArgs& a) {
  const StructuringElement e = element_args(a);
  cv::Mat (*op)(const cv::Mat&, const StructuringElement&) = name == "erode"    ? erode
                                                             : name == "dilate" ? dilate
                                                             : name == "open"   ? open
                                                                                : close;
  return [e, op](const cv::Mat& in, StepReport&) { return op(in, e); };
}

Run rank_step(const StepArgs& a) {
  a.check_known({"p", "size"});
  const std::string w = one_word(a, {"median", "min", "max"});
  if (!w.empty() && a.has("p")) a.fail("p", "give median/min/max or p=, not both");
  const double p = w == "min" ? 0.0 : w == "max" ? 100.0 : a.number("p", 50.0, 0, 100);
  const int size = a.has("size") ? parse_size(a, "size", *a.text("size")).width : 3;
  if (a.has("size") && parse_size(a, "size", *a.text("size")).height != size) a.fail("size", "must be square");
  return [p, size](const cv::Mat& in, StepReport&) { return rank_filter(in, size, p); };
}

Run binarize_step(const StepArgs& a) {
  a.check_known({"t", "size", "c", "weights"});
  BinarizeOptions o;
  std::string mode;
  for (const std::string& w : a.words()) {
    if (w == "invert") {
      o.invert = true;
    } else if (w == "fixed" || w == "otsu" || w == "adaptive") {
      if (!mode.empty()) a.fail("'" + w + "'", "only one of fixed, otsu, adaptive");
      mode = w;
    } else {
      a.fail("'" + w + "'", "unknown word (expected fixed, otsu, adaptive or invert)");
    }
  }
  if (mode.empty())
    mode = a.has("t") ? "fixed" : (a.has("size") || a.has("c") || a.has("weights")) ? "adaptive" : "otsu";
  if (mode != "fixed" && a.has("t")) a.fail("t", "only for fixed");
  if (mode != "adaptive")
    for (const char* k : {"size", "c", "weights"})
      if (a.has(k)) a.fail(k, "only for adaptive");
  o.method = mode == "fixed" ? BinarizeMethod::fixed : mode == "otsu" ? BinarizeMethod::otsu : BinarizeMethod::adaptive;
  o.threshold = a.number("t", o.threshold, 0, 255);
  if (auto s = a.text("size")) {
    o.block_px = parse_size(a, "size", *s).width;
    if (o.block_px < 3) a.fail("size", "must be at least 3");
  }
  o.offset = a.number("c", o.offset, -255, 255);
  o.gaussian = a.choice("weights", "mean", {"mean", "gaussian"}) == "gaussian";
  return [o](const cv::Mat& in, StepReport&) { return binarize(in, o); };
}

cv::Mat parse_kernel(const StepArgs& a, const std::string& text) {
  std::vector<std::vector<double>> rows;
  for (const std::string& row : split(text, ';')) {
    rows.emplace_back();
    for (const std::string& v : split(row, ',')) rows.back().push_back(a.parse_number("kernel", v));
    if (rows.back().size() != rows.front().size()) a.fail("kernel", "rows of different lengths in '" + text + "'");
  }
  const int h = int(rows.size()), w = int(rows.front().size());
  if (h % 2 == 0 || w % 2 == 0 || h > 31 || w > 31)
    a.fail("kernel",
           "needs an odd number (up to 31) of rows and of columns, got " + std::to_string(w) + "x" + std::to_string(h));
  cv::Mat k(h, w, CV_64F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) k.at<double>(y, x) = rows[y][x];
  return k;
}

Run convolve_step(const StepArgs& a) {
  a.check_known({"sigma", "size", "amount", "kernel", "divisor", "offset"});
  const std::string w = one_word(a, {"gaussian", "box", "sharpen"});
  ConvolveOptions o;
  const std::string kind = a.has("kernel") ? "kernel" : w.empty() ? "gaussian" : w;
  if (a.has("kernel") && !w.empty()) a.fail("kernel", "not with '" + w + "'");
  auto only = [&](const char* key, std::initializer_list<const char*> kinds) {
    bool ok = false;
    for (const char* k : kinds) ok = ok || kind == k;
    if (a.has(key) && !ok) a.fail(key, "does not apply to " + kind);
  };
  only("sigma", {"gaussian", "sharpen"});
  only("size", {"box"});
  only("amount", {"sharpen"});
  only("divisor", {"kernel"});
  only("offset", {"kernel"});
  o.kind = kind == "gaussian"  ? ConvolveKind::gaussian
           : kind == "box"     ? ConvolveKind::box
           : kind == "sharpen" ? ConvolveKind::sharpen
                               : ConvolveKind::kernel;
  o.sigma_px = a.number("sigma", o.sigma_px, 0.05, 100);
  if (auto s = a.text("size")) o.size_px = parse_size(a, "size", *s).width;
  o.amount = a.number("amount", o.amount, 0, 100);
  if (auto k = a.text("kernel")) o.kernel = parse_kernel(a, *k);
  o.divisor = a.number("divisor", 0, -1e9, 1e9);
  o.offset = a.number("offset", 0, -255, 255);
  if (a.has("divisor") && o.divisor == 0) a.fail("divisor", "must not be 0");
  return [o](const cv::Mat& in, StepReport&) { return convolve(in, o); };
}

Run edges_step(const StepArgs& a) {
  a.check_known({"aperture", "low", "high"});
  const std::string w = one_word(a, {"sobel", "canny"});
  EdgeOptions o;
  o.method = w == "canny" ? EdgeMethod::canny : EdgeMethod::sobel;
  if (o.method == EdgeMethod::sobel)
    for (const char* k : {"low", "high"})
      if (a.has(k)) a.fail(k, "only for canny");
  o.aperture = a.integer("aperture", 3, 1, 7);
  if (o.aperture % 2 == 0 || (o.method == EdgeMethod::canny && o.aperture < 3))
    a.fail("aperture", o.method == EdgeMethod::canny ? "must be 3, 5 or 7" : "must be 1, 3, 5 or 7");
  o.low = a.number("low", o.low, 0, 1e5);
  o.high = a.number("high", o.high, 0, 1e5);
  if (o.high < o.low) a.fail("high", "must be at least low");
  return [o](const cv::Mat& in, StepReport&) { return edges(in, o); };
}

Run thin_step(const StepArgs& a) {
  a.check_known({});
  const ThinningMethod m =
      one_word(a, {"zhang", "guo"}) == "guo" ? ThinningMethod::guo_hall : ThinningMethod::zhang_suen;
  return [m](const cv::Mat& in, StepReport&) { return thin(in, m); };
}

Run thicken_step(const StepArgs& a) {
  a.check_known({"passes"});
  const std::string w = one_word(a, {}, true);
  if (!w.empty() && a.has("passes")) a.fail("passes", "given twice (bare and as passes=)");
  int passes = a.integer("passes", 1, 0, 255);
  if (!w.empty()) {
    passes = a.parse_integer("passes", w);
    if (passes < 0 || passes > 255) a.fail("passes", "must be in [0, 255], got " + w);
  }
  return [passes](const cv::Mat& in, StepReport&) { return thicken(in, passes); };
}
}  // namespace

const std::vector<std::string>& step_names() {
  static const std::vector<std::string> names{"levels", "equalize", "notch",    "erode", "dilate", "open",   "close",
                                              "rank",   "binarize", "convolve", "edges", "thin",   "thicken"};
  return names;
}

NotchOptions parse_notch_args(const std::string& args, const std::string& where) {
  const StepArgs a(where, args, {"at"});
  a.check_known({"mask", "at", "threshold", "min_freq", "max", "width", "refresh", "spread"});
  one_word(a, {"auto"});
  NotchOptions o;
  const bool mask = a.has("mask"), at = a.has("at");
  if (mask && at) a.fail("at", "give mask= or at=, not both");
  if ((mask || at) && !a.words().empty()) a.fail(mask ? "mask" : "at", "not with 'auto'");
  for (const char* k : {"threshold", "min_freq", "max", "refresh", "spread"})
    if ((mask || at) && a.has(k)) a.fail(k, "only for auto");
  if (mask && a.has("width")) a.fail("width", "not with mask= (the mask is used as painted)");
  o.mode = mask ? NotchMode::mask : at ? NotchMode::listed : NotchMode::automatic;
  o.search.threshold_db = a.number("threshold", o.search.threshold_db, 0, 200);
  o.search.min_freq_cyc_per_px = a.number("min_freq", o.search.min_freq_cyc_per_px, 0, 0.7);
  o.search.max_peaks = a.integer("max", o.search.max_peaks, 0, 256);
  o.width_bins = a.number("width", o.width_bins, 0.5, 64);
  o.refresh_frames = a.integer("refresh", o.refresh_frames, 1, 1000000);
  o.min_spread = a.number("spread", o.min_spread, 0, 1);
  if (auto t = a.text("at")) {
    for (const std::string& pair : split(*t, ';')) {
      const auto uv = split(pair, ',');
      if (uv.size() != 2) a.fail("at", "expected u,v pairs separated by ';', got '" + pair + "'");
      o.at_bins.emplace_back(a.parse_number("at", uv[0]), a.parse_number("at", uv[1]));
    }
  }
  if (auto m = a.text("mask")) {
    try {
      o.mask = image::read_grey8(*m);
    } catch (const InputError& e) {
      a.fail("mask", e.what());
    }
  }
  return o;
}

Step parse_step(const std::string& text, int position, FftPlanning planning) {
  const std::string t = trim(text);
  const auto colon = t.find(':');
  const std::string name = trim(t.substr(0, colon)), args = colon == std::string::npos ? "" : t.substr(colon + 1);
  const std::string where = (name.empty() ? std::string("step") : name) + " (step " + std::to_string(position) + ")";
  if (colon != std::string::npos && trim(args).empty()) throw InputError(where + ": nothing after ':' in '" + t + "'");
  bool known = false;
  for (const auto& n : step_names()) known = known || n == name;
  if (!known) {
    std::string list;
    for (const auto& n : step_names()) list += (list.empty() ? "" : ", ") + n;
    throw InputError("pipeline: step " + std::to_string(position) + ": unknown step '" + name + "' (steps: " + list +
                     ")");
  }
  const StepArgs a(where, args, {"at", "kernel"});
  Run run;
  if (name == "levels")
    run = levels_step(a);
  else if (name == "equalize")
    run = equalize_step(a);
  else if (name == "notch")
    run = notch_step(a, args, planning);
  else if (name == "erode" || name == "dilate" || name == "open" || name == "close")
    run = morphology_step(name, a);
  else if (name == "rank")
    run = rank_step(a);
  else if (name == "binarize")
    run = binarize_step(a);
  else if (name == "convolve")
    run = convolve_step(a);
  else if (name == "edges")
    run = edges_step(a);
  else if (name == "thin")
    run = thin_step(a);
  else
    run = thicken_step(a);
  return {name, t, std::move(run)};
}

}  // namespace multiscope::filter
