#include "multiscope/match/ncc_model.h"

#include <cmath>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "multiscope/common/error.h"
#include "multiscope/image/grey.h"
#include "multiscope/image/pyramid.h"

namespace multiscope::match {

namespace {
constexpr const char* kFormat = "multiscope-model";
constexpr int kVersion = 1;
// The paper's level 4 for 128x128 and Euresys' "minimum reduced area".
constexpr int kMinTopPixels = 64;
// A level whose contrast fell below this share of level 0's carries too little
// of the model to start a search from (fine periodic texture averages away).
constexpr double kMinTopContrast = 0.2;
// Level 0 keeps precomputed rotations only for narrow ranges; wide ranges
// rotate the model on demand at the one angle the coarser levels found.
constexpr int kMaxPrecomputedLevel0Angles = 64;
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

struct NccModel::Data {
  cv::Mat image, mask;
  ModelOptions options;
  int top = 0;
  std::vector<ModelLevel> levels;
  PoseRefiner refiner;
};

NccModel NccModel::create(const cv::Mat& image_in, const cv::Mat& mask_in, const ModelOptions& options) {
  auto d = std::make_shared<Data>();
  d->image = image::to_grey8(image_in, "model");
  if (mask_in.empty()) {
    d->mask = cv::Mat(d->image.size(), CV_8UC1, cv::Scalar(255));
  } else {
    cv::Mat m = image::to_grey8(mask_in, "mask");
    if (m.size() != d->image.size())
      throw InputError("mask: size " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                       " differs from the model's " + std::to_string(d->image.cols) + "x" +
                       std::to_string(d->image.rows));
    cv::threshold(m, d->mask, 0, 255, cv::THRESH_BINARY);
  }
  validate(options.angles, "model angles");
  d->options = options;

  cv::Mat v0;
  d->image.convertTo(v0, CV_32F);
  const Stats s0 = masked_stats(v0, d->mask);
  if (s0.count < 4) throw InputError("model: fewer than 4 model pixels (empty mask?)");
  if (s0.stddev <= 1e-6) throw InputError("model: flat model (zero variance), nothing to correlate");

  // Masked box pyramid, as deep as the model keeps a few pixels with contrast.
  std::vector<cv::Mat> vals{v0}, masks{d->mask};
  std::vector<Stats> stats{s0};
  while (vals.back().cols >= 4 && vals.back().rows >= 4) {
    cv::Mat v, m;
    image::masked_box_halve(vals.back(), masks.back(), v, m);
    const Stats s = masked_stats(v, m);
    if (s.count < 4 || s.stddev <= 1e-6) break;
    vals.push_back(v), masks.push_back(m), stats.push_back(s);
  }
  int auto_top = 0;
  for (int l = 1; l < int(vals.size()); ++l)
    if (stats[l].count >= kMinTopPixels && stats[l].stddev >= kMinTopContrast * s0.stddev) auto_top = l;
  if (options.max_level < -1) throw InputError("model max level: must be -1 (automatic) or >= 0");
  if (options.max_level >= int(vals.size()))
    throw InputError("model max level: " + std::to_string(options.max_level) + " is too coarse for a " +
                     std::to_string(d->image.cols) + "x" + std::to_string(d->image.rows) +
                     " model (at most " + std::to_string(int(vals.size()) - 1) + ")");
  d->top = options.max_level >= 0 ? options.max_level : auto_top;

  const double cx0 = (d->image.cols - 1) / 2.0, cy0 = (d->image.rows - 1) / 2.0;
  const bool rotating = !(options.angles.min_deg == options.angles.max_deg);
  for (int l = 0; l <= d->top; ++l) {
    ModelLevel lv;
    lv.level = l;
    lv.values = vals[l];
    lv.mask = masks[l];
    lv.center_x = image::from_level0(cx0, l);
    lv.center_y = image::from_level0(cy0, l);
    // One step turns the model's far edge by about 2 px at this level.
    lv.angle_step_deg = std::atan(2.0 / std::max(lv.values.cols, lv.values.rows)) * 180.0 / kPi;
    lv.angles_deg = level_angles(options.angles, lv.angle_step_deg, lv.wraps);
    const bool on_demand = rotating && l == 0 && int(lv.angles_deg.size()) > kMaxPrecomputedLevel0Angles;
    if (!on_demand)
      for (double a : lv.angles_deg)
        lv.variants.push_back(make_variant(rotate_model(lv.values, lv.mask, lv.center_x, lv.center_y, a), a));
    d->levels.push_back(std::move(lv));
  }
  d->refiner = PoseRefiner(v0, d->mask, cx0, cy0);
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
const ModelLevel& NccModel::level(int l) const { return d_->levels.at(size_t(l)); }
const PoseRefiner& NccModel::refiner() const { return d_->refiner; }

std::string NccModel::serialize() const {
  cv::FileStorage fs(".json", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::BASE64);
  fs << "format" << kFormat << "version" << kVersion;
  fs << "width" << width() << "height" << height();
  fs << "angle_min_deg" << d_->options.angles.min_deg << "angle_max_deg" << d_->options.angles.max_deg;
  fs << "max_level" << d_->options.max_level;
  fs << "image" << d_->image << "mask" << d_->mask;
  return fs.releaseAndGetString();
}

NccModel NccModel::deserialize(const std::string& bytes, const std::string& what) {
  cv::Mat img, mask;
  ModelOptions opt;
  try {
    cv::FileStorage fs(bytes, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!fs.isOpened()) throw InputError(what + ": not a model file");
    std::string format;
    fs["format"] >> format;
    if (format != kFormat) throw InputError(what + ": not a multiscope model file");
    int version = 0;
    fs["version"] >> version;
    if (version != kVersion)
      throw InputError(what + ": model file version " + std::to_string(version) + " is not supported (this build reads " +
                       std::to_string(kVersion) + ")");
    fs["angle_min_deg"] >> opt.angles.min_deg;
    fs["angle_max_deg"] >> opt.angles.max_deg;
    fs["max_level"] >> opt.max_level;
    fs["image"] >> img;
    fs["mask"] >> mask;
  } catch (const cv::Exception& e) {
    throw InputError(what + ": corrupt model file (" + e.err + ")");
  }
  if (img.empty() || img.type() != CV_8UC1) throw InputError(what + ": model file has no 8-bit model image");
  if (mask.empty() || mask.type() != CV_8UC1 || mask.size() != img.size())
    throw InputError(what + ": model file has no valid mask");
  return create(img, mask, opt);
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
