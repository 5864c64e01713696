#pragma once
// A device stage (the real driver) against the stage emulator process, over
// its pty or its TCP port. Each test ends by asking the emulator whether any
// command asked for a target outside its travel, or its position ever left
// it: neither may happen, whatever the test did.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <future>
#include <string>
#include <thread>

#include "emulator_process.h"
#include "multiscope/stage/open_stage.h"

namespace multiscope::testing {

using namespace std::chrono_literals;

struct Rig {
  std::string protocol;   // pi-gcs, zaber
  std::string transport;  // pty, tcp
};

inline void PrintTo(const Rig& r, std::ostream* os) { *os << r.protocol << " over " << r.transport; }

inline std::string rig_name(const ::testing::TestParamInfo<Rig>& p) {
  std::string n = p.param.protocol + "_" + p.param.transport;
  for (char& c : n)
    if (c == '-') c = '_';
  return n;
}

class DeviceStageTest : public ::testing::TestWithParam<Rig> {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->name());
    for (char& c : name)
      if (c == '/') c = '_';
    dir_ = std::filesystem::temp_directory_path() / ("multiscope-stage-" + name + "-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override {
    stage_.reset();
    if (emulator_) {
      const auto s = emulator_->status();
      EXPECT_EQ(s.at("violations").get<long>(), 0)
          << "a command asked for a target outside travel: " << s.at("last_violation").get<std::string>();
      EXPECT_EQ(s.at("worst_excursion").get<double>(), 0) << "the emulated position left its travel";
    }
    emulator_.reset();
    std::filesystem::remove_all(dir_);
  }

  const std::string& protocol() const { return GetParam().protocol; }

  // Starts the emulator (referenced unless told) and returns its URI.
  std::string start_emulator(std::vector<std::string> args = {"--referenced"}, const std::string& options = "") {
    emulator_ = std::make_unique<EmulatorProcess>(protocol(), dir_, args);
    std::string uri = protocol() + ":";
    uri += GetParam().transport == "tcp" ? "tcp://127.0.0.1:" + std::to_string(emulator_->tcp_port())
                                         : "serial://" + emulator_->link();
    std::string opts = protocol() == "zaber" ? "um_per_step=0.1&axes=1:1,1:2,1:3&origin_um=2000,2000,0" : "";
    if (!options.empty()) opts += (opts.empty() ? "" : "&") + options;
    if (!opts.empty()) uri += "?" + opts;
    return uri;
  }
  // The emulator and the driver on it, with the paper rig's travel.
  stage::DeviceStage& open(std::vector<std::string> args = {"--referenced"}, const std::string& options = "") {
    uri_ = start_emulator(std::move(args), options);
    stage_ = stage::open_device_stage(stage::parse_stage_uri(uri_), stage::StageTravel{});
    return *stage_;
  }

  static stage::MoveRequest to(double x_um, double y_um, double z_um = 0, double speed_um_s = 0) {
    stage::MoveRequest r;
    r.target = {x_um, y_um, z_um};
    r.speed_um_s = speed_um_s;
    return r;
  }
  static stage::MoveResult get(std::future<stage::MoveResult>& f, std::chrono::seconds within = 60s) {
    EXPECT_EQ(f.wait_for(within), std::future_status::ready) << "the move did not end";
    return f.get();
  }
  static bool ready(std::future<stage::MoveResult>& f) { return f.wait_for(0s) == std::future_status::ready; }

  // The emulated axis positions in stage um (the emulator's units converted).
  std::array<double, 3> emulated_um() {
    const auto s = emulator_->status();
    std::array<double, 3> out{};
    for (size_t i = 0; i < 3; ++i) {
      const double v = s.at("axes").at(i).at("position").get<double>();
      out[i] = protocol() == "pi-gcs" ? v * 1000 : v * 0.1 - (i < 2 ? 2000 : 0);
    }
    return out;
  }
  bool emulator_moving() { return emulator_->status().at("moving").get<bool>(); }

  std::filesystem::path dir_;
  std::unique_ptr<EmulatorProcess> emulator_;
  std::unique_ptr<stage::DeviceStage> stage_;
  std::string uri_;
};

}  // namespace multiscope::testing
