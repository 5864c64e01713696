#include "multiscope/camera/camera_set.h"

#include <algorithm>

#include "multiscope/common/error.h"

namespace multiscope::camera {

namespace {

SourceStats operator+(const SourceStats& a, const SourceStats& b) {
  return {a.delivered + b.delivered, a.dropped + b.dropped, a.incomplete + b.incomplete};
}

double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

size_t CameraCapture::live() const {
  return size_t(std::count_if(status.begin(), status.end(), [](const CameraStatus& s) { return s.live; }));
}

CameraSet::CameraSet(std::vector<Camera> cameras, ReconnectPolicy policy)
    : cameras_(std::move(cameras)), links_(cameras_.size()), policy_(policy) {
  if (cameras_.empty()) throw InputError("cameras: none");
  if (!(policy_.first_delay_s > 0) || !(policy_.max_delay_s >= policy_.first_delay_s))
    throw InputError("cameras: reconnect delays must be positive, the first no longer than the longest");
  const auto now = Clock::now();
  for (size_t k = 0; k < cameras_.size(); ++k) {
    const Camera& c = cameras_[k];
    if (!c.source && !c.reopen) throw InputError("camera " + c.name + ": no source");
    if (c.source) continue;
    // Starts down: the first attempt goes out on the first read.
    Link& l = links_[k];
    l.status.live = false;
    l.status.error = "camera " + c.name + ": not opened yet";
    l.down_since = l.next_try = now;
    l.delay_s = policy_.first_delay_s;
  }
}

CameraSet::~CameraSet() = default;
CameraSet::CameraSet(CameraSet&&) noexcept = default;
CameraSet& CameraSet::operator=(CameraSet&&) noexcept = default;

const CameraSet::Camera& CameraSet::at(int camera) const {
  if (camera < 0 || size_t(camera) >= cameras_.size())
    throw InputError("camera " + std::to_string(camera) + ": no such camera (there are " +
                     std::to_string(cameras_.size()) + ")");
  return cameras_[size_t(camera)];
}

const FrameSource& CameraSet::source(int camera) const {
  const Camera& c = at(camera);
  if (!c.source) throw RuntimeFailure(links_[size_t(camera)].status.error);
  return *c.source;
}

const CameraStatus& CameraSet::status(int camera) const {
  at(camera);
  return links_[size_t(camera)].status;
}

// The failed source is closed on the worker too: closing a device that is
// gone waits for its timeouts, and the other cameras must not.
void CameraSet::go_down(size_t k, const std::string& why) {
  Camera& c = cameras_[k];
  Link& l = links_[k];
  l.past = l.past + c.source->stats();
  l.status.live = false;
  l.status.changed = true;
  l.status.error = "camera " + c.name + ": " + why;
  ++l.status.failures;
  l.down_since = Clock::now();
  l.delay_s = policy_.first_delay_s;
  l.next_try = l.down_since + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(l.delay_s));
  l.attempting = false;
  l.pending = std::async(std::launch::async, [dead = std::move(c.source)]() mutable {
    dead.reset();
    return std::unique_ptr<FrameSource>();
  });
}

// Collects the attempt in flight, if it is done, and starts the next one when due.
void CameraSet::try_reopen(size_t k) {
  Camera& c = cameras_[k];
  Link& l = links_[k];
  if (l.pending.valid()) {
    if (l.pending.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
    std::string failure;
    try {
      c.source = l.pending.get();
    } catch (const InputError& e) {
      failure = e.what();
    } catch (const RuntimeFailure& e) {
      failure = e.what();
    }
    if (c.source) {
      l.status.live = true;
      l.status.changed = true;
      l.status.error.clear();
      l.status.reopen_error.clear();
      l.status.down_s = 0;
      ++l.status.reconnects;
      return;
    }
    if (l.attempting) {  // not back yet: wait longer before the next attempt
      l.status.reopen_error = failure.empty() ? "the reopen function gave no source" : failure;
      l.delay_s = std::min(2 * l.delay_s, policy_.max_delay_s);
      l.next_try = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(l.delay_s));
    }
  }
  if (Clock::now() < l.next_try) return;
  l.attempting = true;
  l.pending = std::async(std::launch::async, c.reopen);
}

std::optional<CameraCapture> CameraSet::read() {
  CameraCapture out;
  for (size_t k = 0; k < cameras_.size(); ++k) {
    Camera& c = cameras_[k];
    Link& l = links_[k];
    l.status.changed = false;
    if (!c.source) try_reopen(k);
    std::optional<Frame> f;
    if (c.source) {
      try {
        f = c.source->read();
      } catch (const InputError& e) {
        throw InputError("camera " + c.name + ": " + e.what());
      } catch (const RuntimeFailure& e) {
        if (!c.reopen) throw RuntimeFailure("camera " + c.name + ": " + e.what());
        go_down(k, e.what());
      }
      if (c.source && !f) {
        ended_ = c.name + " (" + c.source->describe() + ")";
        return std::nullopt;
      }
    }
    if (!c.source) {
      l.status.down_s = seconds(Clock::now() - l.down_since);
      l.status.stats = l.past;
      out.raw.emplace_back();
      out.filtered.emplace_back();
    } else {
      l.status.stats = l.past + c.source->stats();
      out.filtered.push_back(c.pipeline.apply(f->image));
      out.raw.push_back(std::move(*f));
    }
    out.status.push_back(l.status);
  }
  return out;
}

CameraCapture CameraSet::capture() {
  std::optional<CameraCapture> c = read();
  if (!c) throw RuntimeFailure("camera " + ended_ + ": no more frames");
  return std::move(*c);
}

void CameraSet::set_pipeline(int camera, const std::string& text) {
  const Camera& c = at(camera);
  filter::Pipeline p;
  try {
    p = filter::Pipeline::parse(text);
  } catch (const InputError& e) {
    throw InputError("camera " + c.name + ": pipeline: " + e.what());
  }
  cameras_[size_t(camera)].pipeline = std::move(p);
}

}  // namespace multiscope::camera
