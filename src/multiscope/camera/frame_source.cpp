#include "multiscope/camera/frame_source.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "multiscope/camera/aravis_source.h"
#include "multiscope/common/error.h"
#include "multiscope/image/grey.h"

namespace multiscope::camera {

namespace {

bool is_pattern(const std::string& p) { return p.find('%') != std::string::npos; }

std::string format_index(const std::string& pattern, uint64_t i) {
  std::vector<char> buf(pattern.size() + 32);
  const int n = std::snprintf(buf.data(), buf.size(), pattern.c_str(), static_cast<unsigned long>(i));
  if (n < 0 || size_t(n) >= buf.size()) throw InputError(pattern + ": not a usable file name pattern");
  return std::string(buf.data(), size_t(n));
}

// Image files in order: a pattern's 0, 1, 2, ... or one file.
class ImageSequence : public FrameSource {
 public:
  ImageSequence(std::string pattern, double fps) : pattern_(std::move(pattern)), fps_(fps) {
    if (is_pattern(pattern_)) {
      // Only %d-style conversions, one of them: anything else is not a frame index.
      const auto pos = pattern_.find('%');
      if (pattern_.find('%', pos + 1) != std::string::npos || pattern_.find_first_of("diu", pos) == std::string::npos)
        throw InputError(pattern_ + ": the pattern must hold one integer conversion such as %04d");
      if (!std::filesystem::exists(format_index(pattern_, 0)))
        throw InputError(pattern_ + ": no first frame (" + format_index(pattern_, 0) + " does not exist)");
    } else if (!std::filesystem::exists(pattern_)) {
      throw InputError(pattern_ + ": no such file");
    }
  }
  std::optional<Frame> read() override {
    const std::string path = is_pattern(pattern_) ? format_index(pattern_, next_) : pattern_;
    if (!is_pattern(pattern_) && next_ > 0) return std::nullopt;
    if (is_pattern(pattern_) && !std::filesystem::exists(path)) return std::nullopt;
    Frame f;
    f.image = image::read_grey8(path);
    f.sequence = next_;
    f.timestamp_s = double(next_) / fps_;
    ++next_;
    return f;
  }
  std::string describe() const override { return "file:" + pattern_; }
  SourceInfo info() const override {
    SourceInfo i;
    i.kind = "file";
    i.id = pattern_;
    i.frame_rate_hz = fps_;
    return i;
  }
  SourceStats stats() const override { return {next_, 0, 0}; }

 private:
  std::string pattern_;
  double fps_;
  uint64_t next_ = 0;
};

// A video file or a live device through cv::VideoCapture.
class Capture : public FrameSource {
 public:
  Capture(std::string what, cv::VideoCapture cap, bool live)
      : what_(std::move(what)), cap_(std::move(cap)), live_(live) {
    t0_ = std::chrono::steady_clock::now();
  }
  std::optional<Frame> read() override {
    cv::Mat raw;
    if (!cap_.read(raw) || raw.empty()) {
      if (live_) throw RuntimeFailure(what_ + ": the device stopped delivering frames");
      return std::nullopt;
    }
    Frame f;
    f.image = image::to_grey8(raw, what_);
    f.sequence = next_++;
    f.timestamp_s = live_ ? std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count()
                          : cap_.get(cv::CAP_PROP_POS_MSEC) / 1000.0;
    return f;
  }
  std::string describe() const override { return what_; }
  SourceInfo info() const override {
    SourceInfo i;
    i.kind = live_ ? "device" : "video";
    i.id = what_.substr(what_.find(':') + 1);
    i.size_px = {int(cap_.get(cv::CAP_PROP_FRAME_WIDTH)), int(cap_.get(cv::CAP_PROP_FRAME_HEIGHT))};
    i.frame_rate_hz = cap_.get(cv::CAP_PROP_FPS);
    return i;
  }
  SourceStats stats() const override { return {next_, 0, 0}; }

 private:
  std::string what_;
  cv::VideoCapture cap_;
  bool live_;
  uint64_t next_ = 0;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace

SourceInfo FrameSource::info() const {
  SourceInfo i;
  i.id = describe();
  return i;
}

std::unique_ptr<FrameSource> open_source(const std::string& spec, double fps) {
  if (!(fps > 0)) throw InputError(spec + ": frame rate must be positive");
  if (spec.rfind("file:", 0) == 0) return std::make_unique<ImageSequence>(spec.substr(5), fps);
  if (spec.rfind("video:", 0) == 0) {
    const std::string path = spec.substr(6);
    if (!std::filesystem::exists(path)) throw InputError(spec + ": no such file");
    cv::VideoCapture cap(path);
    if (!cap.isOpened()) throw InputError(spec + ": cannot open as a video (unknown format or codec)");
    return std::make_unique<Capture>(spec, std::move(cap), false);
  }
  if (spec.rfind("device:", 0) == 0) {
    const std::string n = spec.substr(7);
    char* end = nullptr;
    const long idx = std::strtol(n.c_str(), &end, 10);
    if (n.empty() || *end != '\0' || idx < 0 || idx > 63) throw InputError(spec + ": expected device:N with N 0..63");
    if (!std::filesystem::exists("/dev/video" + n))
      throw InputError(spec + ": no such device (/dev/video" + n + " is missing)");
    cv::VideoCapture cap(int(idx), cv::CAP_V4L2);
    if (!cap.isOpened()) throw InputError(spec + ": the device exists but cannot be opened");
    return std::make_unique<Capture>(spec, std::move(cap), true);
  }
  if (spec.rfind("aravis:", 0) == 0) return open_aravis_source(spec);
  throw InputError(
      spec +
      ": unknown source (use file:PATTERN, video:PATH, device:N or aravis:DEVICE_ID; sim is built from the "
      "rig)");
}

}  // namespace multiscope::camera
