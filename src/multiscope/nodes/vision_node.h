#pragma once
// The vision node: the rig's cameras (opened by the caller's function, which
// is given where the stage node's telemetry says the stage is: a simulated
// camera renders the plate there), each camera's filter pipeline, and the
// multi-view tracker. Every frame it publishes the tracker's results
// ("vision.frame": all targets in all views, and the stage position they
// were seen at) at the camera rate. It answers requests (vision_requests.cpp):
// list, add (by part name, models from the parts database) and remove
// targets; frames as JPEG (polled, or streamed on "vision.images"); a
// camera's pipeline; and the selective field of view or autofocus on the
// stage's z, which run as a CenterTask on a thread of its own. Each frame
// also carries each view's sharpness (the `auto` focus measure of the raw
// frame) and each target's where it lies. The operator may take the stage over
// (the task stops) and hand back.
//
// A camera that fails (a RuntimeFailure of its source, when the rig can
// reopen it: camera::CameraSet) takes only its view down: the node logs it,
// tracks in the other views, reports every camera's status in each
// "vision.frame", answers a request for that view's image with FAILED naming
// the camera, and logs again when the camera is back.
//
// Threads: one loop (cameras, tracking, requests, telemetry) owns everything
// but the task; the task has its own tracker and RemoteStage, and gets each
// new frame set from the loop through a FrameHandoff.
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>
#include <zmq.hpp>

#include "multiscope/camera/camera_set.h"
#include "multiscope/net/request_client.h"
#include "multiscope/net/request_server.h"
#include "multiscope/net/telemetry.h"
#include "multiscope/net/zap_handler.h"
#include "multiscope/nodes/assemble_task.h"
#include "multiscope/nodes/center_task.h"
#include "multiscope/nodes/frame_handoff.h"
#include "multiscope/nodes/node_security.h"
#include "multiscope/record/recorder.h"
#include "multiscope/rig/rig_config.h"
#include "multiscope/stage/stage.h"
#include "multiscope/track/multi_view_tracker.h"

namespace multiscope::nodes {

// Opens the rig's cameras. `stage` tells where the stage is at any moment
// (from the stage node's telemetry), for sources that need it.
// Whether an assembly's status says the part was in the jaws when it ended (closed on, not released).
bool holds_part(const net::pb::TaskStatus& s);

using OpenCamerasFn = std::function<camera::CameraSet(stage::StagePositionFn stage)>;

struct VisionNodeOptions {
  rig::RigConfig rig;  // views, names, the reference camera, the stage's travel
  OpenCamerasFn open_cameras;
  std::string command_endpoint = "tcp://127.0.0.1:*";
  std::string telemetry_endpoint = "tcp://127.0.0.1:*";
  bool curve = true;
  ServerSecurity security;
  // The stage node: commands (a RemoteStage per task) and its telemetry.
  net::RequestClientOptions stage;
  net::SubscriberOptions stage_telemetry;
  std::string parts_db;  // the parts database file
  double frame_rate_hz = 30;
  std::string state_dir;  // recent replies; "" = in memory
  net::LogFn log;
  // Records the loop's streams (docs/record.md): each frame set with the
  // stage position, tracker results, stage telemetry, the commands that
  // change the node with their outcomes, pipeline changes and finished
  // tasks. The owner closes it after run(); the node stops recording (and
  // says so) when it fails.
  std::shared_ptr<record::Recorder> recorder;
  // Where a part's top is in focus, for a focus task's error (the simulator
  // knows; empty elsewhere: the error is reported unknown).
  FocusTruthFn focus_truth;
  // The stage node's simulated world as it publishes it ("stage.world"), for
  // cameras that render it (the simulator's); called on the loop's thread.
  std::function<void(const net::pb::SimWorld&)> on_world;
  // What an assembly needs beyond the parts database (the jaws' models, the
  // mount): without it, AssembleTarget is refused.
  std::optional<AssemblySetup> assembly;
};

class VisionNode {
 public:
  explicit VisionNode(VisionNodeOptions options);  // binds both sockets
  ~VisionNode();
  const std::string& command_endpoint() const { return server_->endpoint(); }
  const std::string& telemetry_endpoint() const { return publisher_->endpoint(); }
  size_t cameras() const { return cameras_->count(); }
  // Runs until `stop` (looked at every few milliseconds).
  void run(const std::atomic<bool>& stop);
  // One request's bytes as the command socket receives them: parsed,
  // deduplicated, handled and recorded as run() does, without the socket
  // (the fuzz target feeds it arbitrary bytes). The reply.
  net::pb::Reply answer(const std::string& request_bytes);
  // One frame set taken, tracked and published, as run() does at the camera rate.
  void step_frame() { process_frame(); }

 private:
  using Clock = std::chrono::steady_clock;
  struct Target {
    int id = 0;
    track::TargetModel model;
    std::optional<cv::Point2d> near_um;
    double near_radius_um = 0;
  };
  struct Stream {  // frames streamed on telemetry
    std::vector<int> views;
    int quality = 80;
    bool raw = false;
    double max_fps = 10;
    Clock::time_point until{}, next{};
  };

  // The loop (vision_node.cpp).
  void process_frame();
  void publish_frame(const track::TrackFrame& f, std::int64_t captured_ns, Clock::time_point t0);
  // Each view's sharpness, and each target's in the views it lies in (vision_focus.cpp).
  void add_sharpness(net::pb::VisionFrame& vf);
  void publish_stream();
  void read_stage_telemetry();
  // Hands the recorder one thing to record; a failure ends the recording.
  void with_recorder(const std::function<void(record::Recorder&)>& what);
  void record_command(const net::pb::Envelope& e, const net::pb::Reply& r);
  stage::StagePosition telemetry_stage() const;
  // A view whose camera is down has a "down" entry with the reason, no JPEG.
  net::pb::FrameImages images(const std::vector<int>& views, int quality, bool raw) const;
  void report_cameras() const;
  // Why the view's camera is down, naming it (as of the last frame).
  std::string down_reason(int view) const;
  void log(const std::string& line) const;

  // Targets and the tracker (vision_targets.cpp).
  net::pb::TargetList target_list() const;
  const net::pb::TargetState* last_state(int target_id) const;
  // Adds `t` to `tracker` where the loop last saw it, or to be acquired.
  void seed(track::MultiViewTracker& tracker, const Target& t) const;
  int add_tracked(track::TargetModel model, std::optional<cv::Point2d> near_um, double radius_um);
  void rebuild_tracker();
  track::TargetModel model_of_part(const std::string& part) const;

  // Requests, one handler each (vision_requests.cpp).
  net::pb::Reply handle(const net::pb::Envelope& e);
  net::pb::Reply handle_and_record(const net::pb::Envelope& e);
  net::pb::Reply list_targets(const net::pb::Envelope& e);
  net::pb::Reply add_target(const net::pb::Envelope& e);
  net::pb::Reply remove_target(const net::pb::Envelope& e);
  net::pb::Reply get_frames(const net::pb::Envelope& e);
  net::pb::Reply stream_frames(const net::pb::Envelope& e);
  net::pb::Reply set_pipeline(const net::pb::Envelope& e);
  net::pb::Reply center_target(const net::pb::Envelope& e);
  net::pb::Reply focus_target(const net::pb::Envelope& e);
  net::pb::Reply assemble_target(const net::pb::Envelope& e);  // vision_assembly.cpp
  // The target a task asks for (by id, or by part name: added when not
  // tracked yet), or an error reply naming what is wrong.
  std::variant<int, net::pb::Reply> task_target(const net::pb::Envelope& e, const std::string& what,
                                                const std::string& part, bool by_id, int target_id);
  net::pb::Reply task_status(const net::pb::Envelope& e);
  net::pb::Reply cancel_task_request(const net::pb::Envelope& e);
  net::pb::Reply take_over(const net::pb::Envelope& e);
  net::pb::Reply hand_back(const net::pb::Envelope& e);

  // The task (vision_task.cpp).
  void start_task(const std::string& task_id, const net::pb::CenterTarget& request, int target_id,
                  TaskKind kind = TaskKind::center);
  // Stops the running task (if any) with `why` and waits for its thread.
  void cancel_task(const std::string& why);
  void finish_task_if_done();
  // The assembly (vision_assembly.cpp): started for the target, and the
  // simulator's truth of a finished one (when the stage node publishes its world).
  void start_assembly(const std::string& task_id, const net::pb::AssembleTarget& request, int target_id,
                      const control::AssemblyGoal& goal);
  void add_assembly_truth(net::pb::TaskStatus& s) const;
  void publish_task_progress();

  VisionNodeOptions options_;
  std::vector<geometry::ViewGeometry> views_;
  int high_view_ = 0;
  zmq::context_t context_;
  std::unique_ptr<net::ZapHandler> zap_;
  std::unique_ptr<net::RequestServer> server_;
  std::unique_ptr<net::Publisher> publisher_;
  std::unique_ptr<net::Subscriber> stage_sub_;
  std::unique_ptr<camera::CameraSet> cameras_;

  // Tracking (the loop's).
  std::unique_ptr<track::MultiViewTracker> tracker_;
  std::vector<Target> targets_;                    // in the tracker's order
  std::vector<net::pb::TargetState> last_states_;  // of the last frame, in the tracker's order
  int next_target_id_ = 1;

  // The newest frames and stage position.
  camera::CameraCapture latest_;
  uint64_t frame_ = 0;
  Clock::time_point start_, next_frame_;
  net::pb::StagePosition stage_;
  bool stage_known_ = false;
  std::int64_t stage_sent_ns_ = 0, world_sent_ns_ = 0;  // when the stage node sent stage_ and world_
  std::optional<Stream> stream_;
  std::string recorded_task_;  // the last finished task recorded (serialised)

  // The task, and what the operator's take-over interrupted.
  FrameHandoff task_frames_;
  std::unique_ptr<NodeTask> task_;
  std::optional<net::pb::TaskStatus> last_task_;  // the newest finished task
  std::optional<net::pb::Envelope> interrupted_;  // the request of the task the operator's take-over stopped
  // The stage node's simulated world, as its telemetry last said.
  std::optional<net::pb::SimWorld> world_;
  bool operator_in_control_ = false;
};

}  // namespace multiscope::nodes
