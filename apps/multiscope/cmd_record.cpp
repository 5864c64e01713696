// multiscope record: a rig's cameras into a recording (docs/record.md). A
// rig of "sim" cameras renders the simulate command's scene (two ICs and the
// gripper) where a simulated stage is, sweeping it along x when asked; other
// rigs' cameras are opened from their URIs. Captures are paced at --fps and
// handed to a record::Recorder; the summary says the rate kept and the bytes
// written per second.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "commands.h"
#include "multiscope/common/error.h"
#include "multiscope/record/recorder.h"
#include "multiscope/rig/rig_cameras.h"
#include "multiscope/sim/sim_camera.h"
#include "multiscope/stage/simulated_stage.h"
#include "sim_scenes.h"
#include "stop_signals.h"

namespace multiscope::cli {

namespace {

using Clock = std::chrono::steady_clock;

struct RecordArgs {
  std::string rig = "paper", out;
  double seconds = 0, fps = 30, sweep_um = 0;
  int64_t frames = 0;
  uint64_t seed = 1;
  bool json = false;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

nlohmann::json summary(const RecordArgs& a, const record::RecorderStats& s, int64_t frames, double span_s,
                       const std::vector<double>& capture_ms, const std::vector<double>& queue_us) {
  nlohmann::json cams = nlohmann::json::array();
  for (const auto& c : s.cameras)
    cams.push_back(
        {{"name", c.name}, {"path", c.path}, {"frames", c.frames}, {"bytes", c.bytes}, {"bigtiff", c.bigtiff}});
  return {{"out", a.out},
          {"frames", frames},
          {"seconds", s.seconds},
          {"target_rate_hz", a.fps},
          {"frame_rate_hz", frames > 1 && span_s > 0 ? double(frames - 1) / span_s : 0.0},
          {"bytes", s.bytes},
          {"bytes_per_s", s.seconds > 0 ? double(s.bytes) / s.seconds : 0.0},
          {"dropped", s.captures_dropped},
          {"queue_peak_bytes", s.queue_peak_bytes},
          {"capture_ms_median", median(capture_ms)},
          {"queue_us_median", median(queue_us)},
          {"queue_us_max", queue_us.empty() ? 0.0 : *std::max_element(queue_us.begin(), queue_us.end())},
          {"events", s.events},
          {"cameras", cams}};
}

void run_record(const RecordArgs& a) {
  if (a.out.empty()) throw InputError("record: --out DIR is required");
  if (a.seconds < 0 || a.frames < 0) throw InputError("record: --seconds and --frames must not be negative");
  if (a.fps < 0) throw InputError("record: --fps must not be negative");
  // A file-size limit must be a RuntimeFailure we report, not a signal that kills us.
  std::signal(SIGXFSZ, SIG_IGN);
  const rig::RigConfig r = rig::load_rig_or_replay(a.rig);
  stage::SimulatedStage st(r.stage);
  const sim::MicroscopeSimulator simulator(sim::optics_preset(r.simulator.empty() ? "paper" : r.simulator),
                                           two_parts_and_gripper(a.seed));
  const bool simulated =
      std::any_of(r.cameras.begin(), r.cameras.end(), [](const rig::CameraConfig& c) { return c.source == "sim"; });
  camera::CameraSet cams =
      simulated ? rig::open_rig_cameras(r, sim::camera_sources(simulator, [&st] { return st.position(); }))
                : rig::open_rig_cameras(r);
  record::Recorder rec(rig::recording_options(r, a.out));
  const std::atomic<bool>& stop = install_stop_signals();
  const auto period = a.fps > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1 / a.fps))
                                : Clock::duration::zero();
  std::vector<double> capture_ms, queue_us;
  int64_t n = 0;
  const auto start = Clock::now();
  auto next = start, last_progress = start, first = start, last = start;
  while (!stop && (a.frames == 0 || n < a.frames) &&
         (a.seconds == 0 || std::chrono::duration<double>(Clock::now() - start).count() < a.seconds)) {
    if (a.sweep_um > 0) {  // the simulated stage sweeps x, 10 s a cycle, within its speed
      stage::MoveRequest m;
      m.target = {a.sweep_um * std::sin(2 * M_PI * double(n) / (10 * std::max(a.fps, 1.0))), 0, 0};
      m.speed_um_s = r.stage.max_speed_um_s;
      if (stage::refusal_reason(r.stage, m).empty()) st.move_to(m);
    }
    std::this_thread::sleep_until(next);
    const auto t0 = Clock::now();
    std::optional<camera::CameraCapture> c = cams.read();
    if (!c) break;  // a finite source ended
    const auto t1 = Clock::now();
    rec.add_capture(c->raw);
    queue_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t1).count());
    capture_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    if (n == 0) first = t0;
    last = t0;
    ++n;
    st.advance(a.fps > 0 ? 1 / a.fps : 1.0 / 30);
    next += period;
    if (next < Clock::now()) next = Clock::now();  // fell behind: the rate drops, frames do not burst
    if (Clock::now() - last_progress > std::chrono::seconds(1)) {
      const record::RecorderStats s = rec.stats();
      std::fprintf(stderr, "record: %lld frames, %.1f MB written, %llu dropped\n", (long long)n, s.bytes / 1e6,
                   (unsigned long long)s.captures_dropped);
      last_progress = Clock::now();
    }
  }
  const record::RecorderStats s = rec.close();
  const nlohmann::json j = summary(a, s, n, std::chrono::duration<double>(last - first).count(), capture_ms, queue_us);
  if (a.json) {
    std::cout << j.dump() << "\n";
    return;
  }
  std::printf("recorded %lld frames of %zu cameras into %s in %.2f s: %.2f Hz (asked %.1f), %.2f MB/s, %llu dropped\n",
              (long long)n, s.cameras.size(), a.out.c_str(), s.seconds, j["frame_rate_hz"].get<double>(), a.fps,
              j["bytes_per_s"].get<double>() / 1e6, (unsigned long long)s.captures_dropped);
  std::printf("  capture %.2f ms (median), queueing %.1f us (median, max %.1f us)\n",
              j["capture_ms_median"].get<double>(), j["queue_us_median"].get<double>(),
              j["queue_us_max"].get<double>());
  for (const auto& c : s.cameras)
    std::printf("  %-8s %llu frames, %.1f MB%s  %s\n", c.name.c_str(), (unsigned long long)c.frames, c.bytes / 1e6,
                c.bigtiff ? " (BigTIFF)" : "", c.path.c_str());
}

}  // namespace

void add_record_command(CLI::App& app) {
  auto a = std::make_shared<RecordArgs>();
  CLI::App* c =
      app.add_subcommand("record", "Record a rig's cameras: OME-TIFF per camera, events, rig (docs/record.md)");
  c->add_option("--rig", a->rig, "paper (default), realistic, a rig JSON file or replay:DIR[@recorded] (a recording)");
  c->add_option("--out", a->out, "The recording's directory (created; must not hold a recording)")->required();
  auto* secs = c->add_option("--seconds", a->seconds, "Stop after this long (default: at Ctrl-C or the sources' end)");
  c->add_option("--frames", a->frames, "Stop after this many captures")->excludes(secs);
  c->add_option("--fps", a->fps, "Capture rate (default 30; 0 = as fast as the cameras deliver)");
  c->add_option("--sweep", a->sweep_um, "Simulator: the stage sweeps x by +- this many um, 10 s a cycle (default 0)");
  c->add_option("--seed", a->seed, "Simulator: plate, noise and IC marking seed (default 1)");
  c->add_flag("--json", a->json, "Print the summary as one JSON object");
  c->callback([a] { run_record(*a); });
}

}  // namespace multiscope::cli
