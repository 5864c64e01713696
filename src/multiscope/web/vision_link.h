#pragma once
// The web node's link to the vision node: it subscribes to the node's
// telemetry (every frame's tracking results on "vision.frame", the JPEG
// frames on "vision.images", the selective-FOV task on "vision.task") and
// keeps the newest frame of each view with its overlay data, for any number
// of pages at once. It asks the node to stream frames only while a page has
// asked for one recently (the stream is a lease it renews), and forwards the
// page's commands: a camera's pipeline, adding a target, centring it.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "multiscope/filter/histogram.h"
#include "multiscope/net/request_client.h"
#include "multiscope/net/telemetry.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::web {

struct VisionLinkOptions {
  net::RequestClientOptions commands;
  net::SubscriberOptions telemetry;
  rig::RigConfig rig;      // views' geometry (box sizes) and the starting pipelines
  double stream_fps = 30;  // asked of the node while pages watch
  int jpeg_quality = 80;
};

// One view's newest frame: the JPEG as the node sent it and its overlay data
// ({seq, time_s, targets: [{id, part, found, score, center_px, corners_px}],
//   levels: {black, white}, stage_um}). A view whose camera is down has no
// JPEG and {seq, view, down: true, error}.
struct ViewFrame {
  std::uint64_t seq = 0;  // the vision node's frame number; 0: none yet
  std::string jpeg;
  nlohmann::json meta;
};

class VisionLink {
 public:
  explicit VisionLink(VisionLinkOptions options);
  ~VisionLink();
  VisionLink(const VisionLink&) = delete;
  VisionLink& operator=(const VisionLink&) = delete;

  std::size_t views() const { return pipelines_.size(); }
  // The first frame of `view` newer than `after`, waiting up to `wait`; nullopt when none came.
  std::optional<ViewFrame> next_frame(int view, std::uint64_t after, std::chrono::milliseconds wait);
  // Every view's newest frame once one is newer than `after` (the node sends
  // all views of a frame together) and, with `max_age`, came at most that
  // long ago (else the next to come), waiting up to `wait`; nullopt when none came.
  std::optional<std::vector<ViewFrame>> next_frames(std::uint64_t after,
                                                    std::optional<std::chrono::milliseconds> max_age,
                                                    std::chrono::milliseconds wait);
  // The grey-level histogram of the view's newest frame (decoded from its
  // JPEG once per frame, only when asked) and that frame's number.
  std::pair<std::uint64_t, filter::Histogram> histogram(int view);
  // Sets the black and white references in the camera's pipeline; returns the
  // new pipeline text. InputError with the node's reason when refused.
  std::string set_levels(int view, double black, double white);
  // The selective field of view on the part nearest to (x_um, y_um) (world):
  // tracks it (unless already tracked there) and centres it; returns the task id.
  std::string center_part(const std::string& part, double x_um, double y_um, double radius_um);
  // Autofocus on the part (the vision node tracks it, or acquires it);
  // returns the task id.
  std::string focus_part(const std::string& part);
  // Picks the part nearest to (x_um, y_um) (world) with the gripper and places it at the goal: (goal_x_um,
  // goal_y_um, goal_angle_deg) on the plate, or the rig's site `site` when not empty; returns the task id.
  std::string assemble_part(const std::string& part, double x_um, double y_um, double radius_um, double goal_x_um,
                            double goal_y_um, double goal_angle_deg, const std::string& site);
  // Cancels the running task (false when none runs).
  bool cancel_task(const std::string& why);
  // The newest task's status as JSON ({} before the first task).
  nlohmann::json task() const;

 private:
  void listen();
  void on_vision_frame(const net::pb::VisionFrame& f);
  void on_images(const net::pb::FrameImages& images);
  net::pb::Reply call(net::pb::Envelope e);
  // The target of `part` tracked within radius_um of (x_um, y_um), or one added to be acquired there.
  int target_near(const std::string& part, double x_um, double y_um, double radius_um);
  void renew_stream_if_watched();

  VisionLinkOptions options_;
  zmq::context_t context_{1};
  std::mutex client_mu_;  // the request client is used by the listener and by requests
  std::unique_ptr<net::RequestClient> client_;

  mutable std::mutex mu_;  // everything below
  std::condition_variable frame_cv_;
  std::vector<std::string> pipelines_;
  std::vector<ViewFrame> latest_;
  std::chrono::steady_clock::time_point images_received_{};  // when latest_ last changed
  std::deque<net::pb::VisionFrame> recent_frames_;           // joined with images by frame number
  std::vector<std::pair<std::uint64_t, filter::Histogram>> histograms_;
  std::optional<net::pb::TaskStatus> task_;
  std::chrono::steady_clock::time_point last_watched_{}, stream_renewed_{};

  std::atomic<bool> quit_{false};
  std::thread listener_;
};

}  // namespace multiscope::web
