#include "multiscope/nodes/frame_handoff.h"

#include <cstdio>

#include "multiscope/common/error.h"

namespace multiscope::nodes {

namespace {
std::string seconds_text(std::chrono::milliseconds t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", double(t.count()) / 1000.0);
  return buf;
}
}  // namespace

void FrameHandoff::publish(const std::vector<cv::Mat>& views, uint64_t frame, stage::StagePosition stage,
                           const std::vector<camera::Frame>& raw, std::int64_t state_unix_ns) {
  auto copy = std::make_shared<std::vector<cv::Mat>>();
  for (const cv::Mat& m : views) copy->push_back(m.clone());
  auto raw_copy = std::make_shared<std::vector<camera::Frame>>(raw);
  for (camera::Frame& f : *raw_copy) f.image = f.image.clone();
  {
    std::lock_guard<std::mutex> lock(mu_);
    latest_ = Frames{std::move(copy), std::move(raw_copy), frame, stage, state_unix_ns};
  }
  cv_.notify_all();
}

std::optional<FrameHandoff::Frames> FrameHandoff::wait_newer(uint64_t after, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!cv_.wait_for(lock, timeout, [&] { return cancelled_ || (latest_ && latest_->frame > after); }))
    throw RuntimeFailure("vision node: no camera frame for " + seconds_text(timeout));
  if (cancelled_) return std::nullopt;
  return latest_;
}

void FrameHandoff::cancel() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    cancelled_ = true;
  }
  cv_.notify_all();
}

bool FrameHandoff::cancelled() const {
  std::lock_guard<std::mutex> lock(mu_);
  return cancelled_;
}

void FrameHandoff::reset() {
  std::lock_guard<std::mutex> lock(mu_);
  latest_.reset();
  cancelled_ = false;
}

uint64_t FrameHandoff::latest_frame() const {
  std::lock_guard<std::mutex> lock(mu_);
  return latest_ ? latest_->frame : 0;
}

camera::CameraCapture to_capture(const FrameHandoff::Frames& f) {
  camera::CameraCapture c;
  if (f.raw) c.raw = *f.raw;
  if (f.views) c.filtered = *f.views;
  for (camera::Frame& r : c.raw)
    if (!r.stage_um) r.stage_um = cv::Point3d(f.stage.x_um, f.stage.y_um, f.stage.z_um);
  return c;
}

}  // namespace multiscope::nodes
