#pragma once
// A GenICam camera (GigE Vision, USB3 Vision) through libaravis as a frame
// source. Frames come in the order the camera sent them, converted to 8-bit
// grey (pixel_format.h), with the camera's own timestamp. A frame that the
// camera sent but that arrived incomplete is counted and skipped; a frame
// that never arrived (a gap in the camera's frame ids, or no free buffer) is
// counted as dropped: stats(). When no frame comes within the URI's
// timeout_s the camera is asked whether it is still there: gone, restarted
// (its control taken from us) or silent, read() throws RuntimeFailure.
// Use one source from one thread at a time (Aravis is not thread-safe per
// device); it may be handed from the thread that opened it to another.
#include <memory>
#include <string>

#include "multiscope/camera/frame_source.h"

namespace multiscope::camera {

// Opens "aravis:DEVICE_ID[?options]" (aravis_uri.h), configures it and starts
// its stream. InputError for a bad URI, an unknown device id, a feature the
// camera lacks or a value it refuses, each naming the camera; RuntimeFailure
// when the camera is there but fails.
std::unique_ptr<FrameSource> open_aravis_source(const std::string& uri);

}  // namespace multiscope::camera
