#pragma once
// Records the station's streams into a directory (docs/record.md):
//
//   DIR/<camera>.ome.tif   each camera's frames, with time, stage position, exposure
//   DIR/events.jsonl       one event per line: stage telemetry, commands and
//                          their outcomes, tracker results, task status, pipelines
//   DIR/rig.json           the rig as it was when recording started
//
// The frame path only queues: add_capture() hands the frames' buffers (no
// copy: cv::Mat shares them, and nothing may write into them afterwards) to
// one writer thread, which writes the pages and the events. The queue is
// bounded in bytes: a capture that does not fit is dropped whole (every
// camera's frame of that moment, so the cameras' pages stay aligned), counted,
// and an event says so; the frame path never waits for the disk.
//
// When the file system refuses a write (a full disk), the writer closes every
// file with what was written so far (readable: ome_tiff_writer.h) and stops;
// the next add_*() or close() is a RuntimeFailure saying what happened.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "multiscope/camera/frame_source.h"
#include "multiscope/record/event_log.h"
#include "multiscope/record/ome_tiff_writer.h"
#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::record {

struct RecordedCamera {
  std::string name;  // the file's name: NAME.ome.tif
  cv::Size size_px;
  std::optional<double> um_per_px_x, um_per_px_y;  // OME PhysicalSizeX/Y
};

struct RecorderOptions {
  std::string dir;
  std::vector<RecordedCamera> cameras;
  std::string rig_json;  // written as rig.json ("" = no rig.json)
  size_t queue_bytes =
      size_t(128) << 20;         // frames waiting for the disk, at most (about 4 s of three 640x480 cameras at 30 Hz)
  size_t queue_events = 100000;  // events waiting, at most
  uint64_t bigtiff_threshold_bytes = (uint64_t(1) << 32) - 1;
};

struct CameraRecordStats {
  std::string name, path;
  uint64_t frames = 0, bytes = 0;
  bool bigtiff = false;
};

struct RecorderStats {
  std::vector<CameraRecordStats> cameras;
  uint64_t captures = 0;          // handed to add_capture
  uint64_t captures_dropped = 0;  // of those, dropped because the queue was full
  uint64_t events = 0, events_dropped = 0;
  size_t queue_peak_bytes = 0;
  uint64_t bytes = 0;   // written: pages, metadata, events, rig.json
  double seconds = 0;   // since the recorder started
  std::string failure;  // the writer's failure, "" while none
};

class Recorder {
 public:
  // Creates DIR (InputError when it already holds a recording, a camera name
  // is empty, repeated or not a file name) and its files (RuntimeFailure).
  explicit Recorder(RecorderOptions options);
  ~Recorder();  // closes, reporting nothing
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // One frame per camera, in the cameras' order. Returns the plane index the
  // frames get in every camera's file, or nothing when the capture was
  // dropped. Frames without a stage position get `stage_um` when given. An
  // empty frame is a camera that was down: its page is black, without time
  // or position, and a "missing" event names the plane and the cameras.
  // InputError for the wrong number of frames; RuntimeFailure once the writer failed.
  std::optional<uint64_t> add_capture(const std::vector<camera::Frame>& frames,
                                      std::optional<cv::Point3d> stage_um = std::nullopt);
  // An event line: `fields` (an object) with "type" and "t_s" (seconds since
  // the recorder started) added in front.
  void add_event(const std::string& type, nlohmann::json fields = nlohmann::json::object());
  // The tracker's results on the frames of plane `plane` (nothing: a dropped capture).
  void add_track(std::optional<uint64_t> plane, const track::TrackFrame& frame);

  RecorderStats stats() const;
  // Writes what is queued, closes every file. RuntimeFailure when writing failed.
  RecorderStats close();
  const std::string& dir() const { return opt_.dir; }

 private:
  struct Item {
    std::vector<camera::Frame> frames;  // a capture, or empty for an event
    std::string type;                   // the event's
    double t_s = 0;
    nlohmann::json event;
    size_t bytes = 0;
  };
  void run();
  void write(Item& item);
  void close_files();
  void fail(const std::string& why);
  double now_s() const;

  RecorderOptions opt_;
  std::chrono::steady_clock::time_point start_;
  std::vector<std::unique_ptr<OmeTiffWriter>> writers_;  // the writer thread's
  std::unique_ptr<EventLog> events_;                     // the writer thread's
  uint64_t rig_bytes_ = 0;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Item> queue_;
  size_t queued_bytes_ = 0, queued_events_ = 0;
  bool closing_ = false, closed_ = false;
  uint64_t planes_ = 0;       // captures accepted
  uint64_t event_bytes_ = 0;  // of events.jsonl, as the writer last saw it
  RecorderStats stats_;
  std::thread thread_;
};

}  // namespace multiscope::record
