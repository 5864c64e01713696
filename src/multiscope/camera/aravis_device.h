#pragma once
// The camera module's own wrapping of libaravis (a private dependency: only
// the module's .cpp files include this): opening a camera by id, GError to
// our two error classes, and a camera configured from an aravis: URI with
// its feature names mapped per camera (ExposureTime or ExposureTimeAbs, Gain
// or GainRaw...). Aravis is not thread-safe per device: one thread at a time.
#include <arv.h>

#include <memory>
#include <string>

#include "multiscope/camera/aravis_uri.h"
#include "multiscope/camera/frame_source.h"

namespace multiscope::camera::aravis {

struct Unref {
  void operator()(void* p) const {
    if (p) g_object_unref(p);
  }
};
template <class T>
using GPtr = std::unique_ptr<T, Unref>;

// Throws `e` (and frees it) prefixed by `what`: InputError for what the
// camera does not have or refuses as a value, RuntimeFailure for the device
// or the link failing. Nothing when `e` is null.
void throw_if(GError* e, const std::string& what);

// InputError when no camera has the id (`multiscope camera list` shows them),
// RuntimeFailure when it is there but cannot be opened.
GPtr<ArvCamera> open_camera(const std::string& device_id);

// "aravis:Aravis-Fake-GV01 (Aravis Fake)": how messages name the camera.
std::string camera_name(ArvCamera* camera, const std::string& device_id);

// Sets the region, pixel format, exposure, gain, frame rate, trigger,
// packet size and the URI's GenICam features, in that order. InputError
// naming the feature and the camera for a feature the camera lacks or a
// value it does not take.
void configure(ArvCamera* camera, const AravisOptions& options, const std::string& who);

// Size, pixel format, frame rate, exposure and gain with their ranges, as
// the camera has them now.
SourceInfo read_info(ArvCamera* camera, const std::string& device_id);

// The feature this camera uses for exposure (µs), gain and frame rate; empty
// when it has none.
std::string exposure_feature(ArvDevice* device);
std::string gain_feature(ArvDevice* device);
std::string frame_rate_feature(ArvDevice* device);

}  // namespace multiscope::camera::aravis
