#include "multiscope/match/ncc_model.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "multiscope/common/base64.h"
#include "multiscope/common/error.h"
#include "multiscope/image/grey.h"
#include "multiscope/image/pyramid.h"

namespace multiscope::match {

namespace {
constexpr const char* kFormat = "multiscope-model";
// Version 2 adds the scale range; a model without one is written as version 1,
// byte for byte what earlier builds wrote and read.
constexpr int kVersion = 2;
// The paper's level 4 for 128x128 and Euresys' "minimum reduced area".
constexpr int kMinTopPixels = 64;
// A level whose contrast fell below this share of level 0's carries too little
// of the model to start a search from (fine periodic texture averages away).
constexpr double kMinTopContrast = 0.2;
// A level of fewer pixels may still be the top when it kept its contrast:
// pixels x contrast^2 (the signal its correlations rest on) at least this.
// A sharp-edged part (the low zoom's 84x54 IC: 60 pixels at 62 % contrast)
// qualifies; fine texture (a 56x56 random texture: 49 at 33 %) does not. The
// top level's exhaustive scan costs 32 times less per level.
constexpr int kMinSharpTopPixels = 48;
constexpr double kMinSharpTopSignal = 20.0;
// Level 0 keeps precomputed rotations only for narrow ranges; wide ranges
// rotate the model on demand at the one angle the coarser levels found.
constexpr int kMaxPrecomputedLevel0Angles = 64;
// Bytes of variants a model keeps made (beyond its top level's); past this
// they are made for the search that needs them and dropped after it.
constexpr int64_t kVariantBudgetBytes = 24 << 20;
constexpr double kPi = 3.14159265358979323846;

struct Stats {
  int64_t count = 0;
  double stddev = 0;
};
Stats masked_stats(const cv::Mat& v32, const cv::Mat& m8) {
  cv::Scalar mean, sd;
  Stats s;
  s.count = cv::countNonZero(m8);
  if (s.count == 0) return s;
  cv::meanStdDev(v32, mean, sd, m8);
  s.stddev = sd[0];
  return s;
}

std::vector<double> level_angles(const AngleRange& r, double step, bool& wraps) {
  wraps = false;
  if (r.min_deg == r.max_deg) return {r.min_deg};
  std::vector<double> out;
  if (r.full_circle()) {
    wraps = true;
    const int n = int(std::ceil(360.0 / step));
    for (int i = 0; i < n; ++i) out.push_back(r.min_deg + 360.0 * i / n);
    return out;
  }
  const int n = int(std::ceil((r.max_deg - r.min_deg) / step)) + 1;
  for (int i = 0; i < n; ++i) out.push_back(r.min_deg + (r.max_deg - r.min_deg) * i / (n - 1));
  return out;
}

// Scales at the centres of equal steps (in log scale) of at most `step`:
// every scale of the range lies within half a step of one. {1} for 1:1.
std::vector<double> level_scales(const ScaleRange& r, double step) {
  if (r.single()) return {r.min};
  const double span = std::log(r.max / r.min);
  const int n = std::max(1, int(std::ceil(span / step - 1e-9)));
  std::vector<double> out;
  for (int i = 0; i < n; ++i) out.push_back(r.min * std::exp(span * (i + 0.5) / n));
  return out;
}
}  // namespace

int ModelLevel::nearest_angle(double a) const {
  const int n = int(angles_deg.size());
  if (n == 1) return 0;
  const double a0 = angles_deg.front();
  const double step = wraps ? 360.0 / n : (angles_deg.back() - a0) / (n - 1);
  double rel = a - a0;
  if (wraps) rel = std::fmod(std::fmod(rel, 360.0) + 360.0, 360.0);
  int k = int(std::lround(rel / step));
  if (wraps) return ((k % n) + n) % n;
  return std::clamp(k, 0, n - 1);
}

int ModelLevel::nearest_scale(double sc) const {
  const int n = int(scales.size());
  if (n == 1) return 0;
  const double step = std::log(scales[1] / scales[0]);
  return std::clamp(int(std::lround(std::log(sc / scales[0]) / step)), 0, n - 1);
}

std::shared_ptr<const TemplateVariant> ModelLevel::variant(int k, int j, bool scan_form) const {
  const size_t i = size_t(k) + angles_deg.size() * size_t(j);
  if (!variants.empty()) return std::shared_ptr<const TemplateVariant>(std::shared_ptr<void>(), &variants.at(i));
  const double a = angles_deg.at(size_t(k)), sc = scales.at(size_t(j));
  auto make = [&] { return make_variant(rotate_model(values, mask, center_x, center_y, a, sc), a, sc, scan_form); };
  if (scan_form) return std::make_shared<const TemplateVariant>(make());  // another top level than the model's
  return cache->get(i, make);
}

struct NccModel::Data {
  cv::Mat image, mask;
  ModelOptions options;
  int top = 0, sharp_top = 0;
  std::vector<ModelLevel> levels;
  PoseRefiner refiner;
  RotatedScorer scorer;
};

namespace {
// The model's grey image and its mask (255 = model pixel), checked.
void read_model_image(const cv::Mat& image_in, const cv::Mat& mask_in, cv::Mat& image, cv::Mat& mask) {
  image = image::to_grey8(image_in, "model");
  if (mask_in.empty()) {
    mask = cv::Mat(image.size(), CV_8UC1, cv::Scalar(255));
    return;
  }
  cv::Mat m = image::to_grey8(mask_in, "mask");
  if (m.size() != image.size())
    throw InputError("mask: size " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                     " differs from the model's " + std::to_string(image.cols) + "x" + std::to_string(image.rows));
  cv::threshold(m, mask, 0, 255, cv::THRESH_BINARY);
}

// The masked box pyramid, as deep as the model keeps a few pixels with
// contrast, and the levels a search may start from.
struct ModelPyramid {
  std::vector<cv::Mat> vals, masks;
  int auto_top = 0, sharp_top = 0;
};
ModelPyramid model_pyramid(const cv::Mat& v0, const cv::Mat& mask0, const Stats& s0) {
  ModelPyramid p{{v0}, {mask0}};
  std::vector<Stats> stats{s0};
  while (p.vals.back().cols >= 4 && p.vals.back().rows >= 4) {
    cv::Mat v, m;
    image::masked_box_halve(p.vals.back(), p.masks.back(), v, m);
    const Stats s = masked_stats(v, m);
    if (s.count < 4 || s.stddev <= 1e-6) break;
    p.vals.push_back(v), p.masks.push_back(m), stats.push_back(s);
  }
  for (int l = 1; l < int(p.vals.size()); ++l) {
    const double c = stats[size_t(l)].stddev / s0.stddev;
    const int64_t n = stats[size_t(l)].count;
    if (n >= kMinTopPixels && c >= kMinTopContrast) p.auto_top = l;
    if (n >= kMinSharpTopPixels && double(n) * c * c >= kMinSharpTopSignal) p.sharp_top = l;
  }
  return p;
}

// Level l of the model: its angles and scales and, at a top level (searched
// exhaustively), every variant in both forms; elsewhere a cache that makes
// them on first use.
ModelLevel model_level(const ModelPyramid& p, int l, int top, int sharp_top, const ModelOptions& options,
                       const std::shared_ptr<std::atomic<int64_t>>& budget) {
  ModelLevel lv;
  lv.level = l;
  lv.values = p.vals[size_t(l)];
  lv.mask = p.masks[size_t(l)];
  lv.center_x = image::from_level0((p.vals[0].cols - 1) / 2.0, l);
  lv.center_y = image::from_level0((p.vals[0].rows - 1) / 2.0, l);
  // One step moves the model's far edge by about 2 px at this level (at
  // the largest scale searched), turning or scaling.
  const double reach = std::max(lv.values.cols, lv.values.rows) * options.scales.max;
  lv.angle_step_deg = std::atan(2.0 / reach) * 180.0 / kPi;
  lv.angles_deg = level_angles(options.angles, lv.angle_step_deg, lv.wraps);
  lv.scale_step = 2.0 / reach;
  lv.scales = level_scales(options.scales, lv.scale_step);
  const size_t n = lv.angles_deg.size() * lv.scales.size();
  lv.on_demand = l == 0 && l<top&& int(n)> kMaxPrecomputedLevel0Angles;
  if (l == top || l == sharp_top) {
    for (double sc : lv.scales)
      for (double a : lv.angles_deg)
        lv.variants.push_back(
            make_variant(rotate_model(lv.values, lv.mask, lv.center_x, lv.center_y, a, sc), a, sc, true));
  } else {
    lv.cache = std::make_shared<const VariantCache>(n, budget);
  }
  return lv;
}
}  // namespace

NccModel NccModel::create(const cv::Mat& image_in, const cv::Mat& mask_in, const ModelOptions& options) {
  auto d = std::make_shared<Data>();
  read_model_image(image_in, mask_in, d->image, d->mask);
  validate(options.angles, "model angles");
  validate(options.scales, "model scales");
  d->options = options;

  cv::Mat v0;
  d->image.convertTo(v0, CV_32F);
  const Stats s0 = masked_stats(v0, d->mask);
  if (s0.count < 4) throw InputError("model: fewer than 4 model pixels (empty mask?)");
  if (s0.stddev <= 1e-6) throw InputError("model: flat model (zero variance), nothing to correlate");
  const ModelPyramid pyr = model_pyramid(v0, d->mask, s0);
  const int levels = int(pyr.vals.size());
  if (options.max_level < -1) throw InputError("model max level: must be -1 (automatic) or >= 0");
  if (options.max_level >= levels)
    throw InputError("model max level: " + std::to_string(options.max_level) + " is too coarse for a " +
                     std::to_string(d->image.cols) + "x" + std::to_string(d->image.rows) + " model (at most " +
                     std::to_string(levels - 1) + ")");
  d->top = options.max_level >= 0 ? options.max_level : pyr.auto_top;
  d->sharp_top = options.max_level >= 0 ? options.max_level : std::max(pyr.auto_top, pyr.sharp_top);

  auto budget = std::make_shared<std::atomic<int64_t>>(kVariantBudgetBytes);
  d->levels.reserve(size_t(d->sharp_top) + 1);  // ModelLevel moves may copy (cv::Mat's move is not noexcept)
  for (int l = 0; l <= d->sharp_top; ++l)
    d->levels.push_back(model_level(pyr, l, d->top, d->sharp_top, options, budget));
  const double cx0 = (d->image.cols - 1) / 2.0, cy0 = (d->image.rows - 1) / 2.0;
  d->refiner = PoseRefiner(v0, d->mask, cx0, cy0);
  d->scorer = RotatedScorer(v0, d->mask, cx0, cy0);
  NccModel m;
  m.d_ = std::move(d);
  return m;
}

int NccModel::width() const { return d_->image.cols; }
int NccModel::height() const { return d_->image.rows; }
const cv::Mat& NccModel::image() const { return d_->image; }
const cv::Mat& NccModel::mask() const { return d_->mask; }
const ModelOptions& NccModel::options() const { return d_->options; }
int NccModel::top_level() const { return d_->top; }
int NccModel::sharp_top_level() const { return d_->sharp_top; }
const ModelLevel& NccModel::level(int l) const { return d_->levels.at(size_t(l)); }
const PoseRefiner& NccModel::refiner() const { return d_->refiner; }
const RotatedScorer& NccModel::scorer() const { return d_->scorer; }

std::string NccModel::serialize() const {
  auto pixels = [](const cv::Mat& m) {
    const cv::Mat c = m.isContinuous() ? m : m.clone();
    return base64_encode(std::string(reinterpret_cast<const char*>(c.data), c.total()));
  };
  nlohmann::json j = {{"format", kFormat},
                      {"version", d_->options.scales.is_one() ? 1 : kVersion},
                      {"width", width()},
                      {"height", height()},
                      {"angle_min_deg", d_->options.angles.min_deg},
                      {"angle_max_deg", d_->options.angles.max_deg},
                      {"max_level", d_->options.max_level},
                      {"image", pixels(d_->image)},
                      {"mask", pixels(d_->mask)}};
  if (!d_->options.scales.is_one()) {
    j["scale_min"] = d_->options.scales.min;
    j["scale_max"] = d_->options.scales.max;
  }
  return j.dump(1);
}

NccModel NccModel::deserialize(const std::string& bytes, const std::string& what) {
  nlohmann::json j = nlohmann::json::parse(bytes, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) throw InputError(what + ": not a model file (corrupt or not JSON)");
  if (!j.contains("format") || !j["format"].is_string() || j["format"].get<std::string>() != kFormat)
    throw InputError(what + ": not a multiscope model file");
  if (!j.contains("version") || !j["version"].is_number_integer())
    throw InputError(what + ": model file has no version");
  const int version = j["version"].get<int>();
  if (version < 1 || version > kVersion)
    throw InputError(what + ": model file version " + std::to_string(version) + " is not supported (this build reads " +
                     "1.." + std::to_string(kVersion) + ")");
  auto number = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number())
      throw InputError(what + ": corrupt model file (missing '" + std::string(key) + "')");
    return j[key].get<double>();
  };
  const double wd = number("width"), hd = number("height");
  if (wd < 1 || hd < 1 || wd > 65536 || hd > 65536 || wd != std::floor(wd) || hd != std::floor(hd))
    throw InputError(what + ": corrupt model file (bad width or height)");
  const int w = int(wd), h = int(hd);
  ModelOptions opt;
  opt.angles.min_deg = number("angle_min_deg");
  opt.angles.max_deg = number("angle_max_deg");
  const double max_level = number("max_level");
  if (max_level < -1 || max_level > 30 || max_level != std::floor(max_level))
    throw InputError(what + ": corrupt model file (bad max_level)");
  opt.max_level = int(max_level);
  if (version >= 2) {
    for (const char* key : {"scale_min", "scale_max"})
      if (!j.contains(key) || !j[key].is_number())
        throw InputError(what + ": corrupt model file (version " + std::to_string(version) + " without '" + key + "')");
    opt.scales.min = number("scale_min");
    opt.scales.max = number("scale_max");
  }
  auto pixels = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_string())
      throw InputError(what + ": corrupt model file (missing '" + std::string(key) + "')");
    const auto raw = base64_decode(j[key].get<std::string>());
    if (!raw) throw InputError(what + ": corrupt model file ('" + std::string(key) + "' is not valid base64)");
    if (raw->size() != size_t(w) * size_t(h))
      throw InputError(what + ": corrupt model file ('" + std::string(key) + "' has " + std::to_string(raw->size()) +
                       " bytes for a " + std::to_string(w) + "x" + std::to_string(h) + " model)");
    cv::Mat m(h, w, CV_8UC1);
    std::memcpy(m.data, raw->data(), raw->size());
    return m;
  };
  const cv::Mat img = pixels("image"), mask = pixels("mask");
  try {
    return create(img, mask, opt);
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
}

void NccModel::save(const std::string& path) const {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open for writing");
  const std::string s = serialize();
  f.write(s.data(), std::streamsize(s.size()));
  if (!f) throw InputError(path + ": write failed");
}

NccModel NccModel::load(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": no such file or not readable");
  std::ostringstream ss;
  ss << f.rdbuf();
  return deserialize(ss.str(), path);
}

bool NccModel::looks_like_model_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char buf[256] = {};
  f.read(buf, sizeof buf);
  return std::string(buf, size_t(f.gcount())).find(kFormat) != std::string::npos;
}

}  // namespace multiscope::match
