#include "multiscope/camera/camera_set.h"

#include "multiscope/common/error.h"

namespace multiscope::camera {

CameraSet::CameraSet(std::vector<Camera> cameras) : cameras_(std::move(cameras)) {
  if (cameras_.empty()) throw InputError("cameras: none");
  for (const Camera& c : cameras_)
    if (!c.source) throw InputError("camera " + c.name + ": no source");
}

const CameraSet::Camera& CameraSet::at(int camera) const {
  if (camera < 0 || size_t(camera) >= cameras_.size())
    throw InputError("camera " + std::to_string(camera) + ": no such camera (there are " +
                     std::to_string(cameras_.size()) + ")");
  return cameras_[size_t(camera)];
}

std::optional<CameraCapture> CameraSet::read() {
  CameraCapture out;
  for (Camera& c : cameras_) {
    std::optional<Frame> f;
    try {
      f = c.source->read();
    } catch (const InputError& e) {
      throw InputError("camera " + c.name + ": " + e.what());
    } catch (const RuntimeFailure& e) {
      throw RuntimeFailure("camera " + c.name + ": " + e.what());
    }
    if (!f) {
      ended_ = c.name + " (" + c.source->describe() + ")";
      return std::nullopt;
    }
    out.filtered.push_back(c.pipeline.apply(f->image));
    out.raw.push_back(std::move(*f));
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
