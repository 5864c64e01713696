// The vision node's telemetry on loopback, with the real node (in this
// process, on the paper rig's simulator, the demo IC tracked in three views):
//   BM_NodesVisionTelemetryLatency: publish -> subscriber latency of
//     "vision.frame" messages (median and p99 as counters; target <= 2 ms);
//   BM_NodesVisionTelemetrySustained/SECONDS: "vision.frame" plus the three
//     views as JPEG on "vision.images", both at 30 fps, for SECONDS (60 is the
//     figure to report; shorter runs for CI), with the process's resident
//     memory at start and end, and the messages lost.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include "experiments/demo_part.h"
#include "multiscope/db/parts_db.h"
#include "multiscope/net/request_client.h"
#include "multiscope/net/telemetry.h"
#include "multiscope/nodes/vision_node.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/sim/sim_camera.h"

namespace {

using namespace multiscope;
namespace pb = net::pb;
using namespace std::chrono_literals;

double rss_mb() {
  std::ifstream f("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  f >> pages_total >> pages_resident;
  return double(pages_resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// A vision node on a thread, tracking the demo IC; no stage node (the stage stays at the origin).
class RunningVisionNode {
 public:
  RunningVisionNode() {
    dir_ = std::filesystem::temp_directory_path() / ("multiscope-bench-nodes-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    nodes::VisionNodeOptions o;
    o.rig = rig::rig_preset("paper");
    sim::Scene scene = sim::default_scene(1);
    scene.parts[0].x_um = 700, scene.parts[0].y_um = 450, scene.parts[0].angle_deg = 15;
    const sim::MicroscopeSimulator simulator(sim::optics_preset("paper"), scene);
    o.open_cameras = [r = o.rig, simulator](stage::StagePositionFn stage) {
      return rig::open_rig_cameras(r, sim::camera_sources(simulator, std::move(stage), 1));
    };
    o.curve = false;
    o.parts_db = (dir_ / "parts.sqlite").string();
    db::PartsDb parts = db::PartsDb::open(o.parts_db);
    experiments::ensure_demo_part(parts, o.rig,
                                  sim::MicroscopeSimulator(sim::optics_preset("paper"), sim::default_scene(1)));
    o.frame_rate_hz = 30;
    node_ = std::make_unique<nodes::VisionNode>(o);
    thread_ = std::thread([this] { node_->run(stop_); });
    net::RequestClientOptions c;
    c.endpoint = node_->command_endpoint();
    c.timeout = 5000ms;
    net::RequestClient client(context_, c);
    pb::Envelope add;
    add.mutable_add_target()->set_part("IC");
    client.request(add);
  }
  ~RunningVisionNode() {
    stop_ = true;
    thread_.join();
    node_.reset();
    std::filesystem::remove_all(dir_);
  }
  const std::string& telemetry() const { return node_->telemetry_endpoint(); }
  const std::string& commands() const { return node_->command_endpoint(); }
  zmq::context_t& context() { return context_; }

 private:
  std::filesystem::path dir_;
  zmq::context_t context_{1};
  std::unique_ptr<nodes::VisionNode> node_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

void BM_NodesVisionTelemetryLatency(benchmark::State& state) {
  RunningVisionNode node;
  net::SubscriberOptions so;
  so.endpoint = node.telemetry();
  so.topics = {"vision.frame"};
  net::Subscriber sub(node.context(), so);
  std::vector<double> latency_us;
  for (auto _ : state) {
    const auto m = sub.receive(5s);
    if (!m) {
      state.SkipWithError("no vision telemetry");
      break;
    }
    latency_us.push_back(double(m->received_unix_ns - m->message.sent_unix_ns()) / 1e3);
  }
  state.counters["median_us"] = percentile(latency_us, 0.5);
  state.counters["p99_us"] = percentile(latency_us, 0.99);
}
BENCHMARK(BM_NodesVisionTelemetryLatency)->Iterations(300)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_NodesVisionTelemetrySustained(benchmark::State& state) {
  const double seconds = double(state.range(0));
  for (auto _ : state) {
    RunningVisionNode node;
    net::SubscriberOptions so;
    so.endpoint = node.telemetry();
    so.topics = {"vision."};
    net::Subscriber sub(node.context(), so);
    std::this_thread::sleep_for(300ms);
    net::RequestClientOptions c;
    c.endpoint = node.commands();
    net::RequestClient client(node.context(), c);
    const auto start = std::chrono::steady_clock::now();
    double rss_start = 0;
    long frames = 0, images = 0, lost = 0, image_bytes = 0;
    uint64_t last_sequence = 0;
    std::vector<double> latency_us;
    auto next_renewal = start;
    while (std::chrono::steady_clock::now() - start < std::chrono::duration<double>(seconds)) {
      if (std::chrono::steady_clock::now() >= next_renewal) {  // the subscriber's lease on the images
        pb::Envelope s;
        s.mutable_stream_frames()->set_enable(true);
        s.mutable_stream_frames()->set_max_fps(30);
        s.mutable_stream_frames()->set_lease_s(5);
        client.request(s);
        next_renewal += 2s;
      }
      const auto m = sub.receive(1s);
      if (!m) continue;
      if (last_sequence && m->message.sequence() > last_sequence + 1)
        lost += long(m->message.sequence() - last_sequence - 1);
      last_sequence = m->message.sequence();
      if (m->topic == "vision.frame") {
        ++frames;
        latency_us.push_back(double(m->received_unix_ns - m->message.sent_unix_ns()) / 1e3);
      } else if (m->topic == "vision.images") {
        ++images;
        for (const auto& v : m->message.frame_images().views()) image_bytes += long(v.jpeg().size());
      }
      if (rss_start == 0 && std::chrono::steady_clock::now() - start > 2s) rss_start = rss_mb();  // after warm-up
    }
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.counters["frames_per_s"] = double(frames) / elapsed;
    state.counters["images_per_s"] = double(images) / elapsed;
    state.counters["image_kb"] = images ? double(image_bytes) / double(images) / 1024.0 : 0;
    state.counters["lost"] = double(lost);
    state.counters["median_us"] = percentile(latency_us, 0.5);
    state.counters["rss_start_mb"] = rss_start;
    state.counters["rss_end_mb"] = rss_mb();
  }
}
BENCHMARK(BM_NodesVisionTelemetrySustained)->Arg(60)->Arg(10)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
