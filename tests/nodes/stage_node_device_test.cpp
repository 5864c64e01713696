// The stage node running a real driver (the rig's stage.driver) against each
// stage emulator: home through the node references the controller, and the
// selective field of view centres the part through the node and the driver.
#include <iostream>

#include "multiscope/control/selective_fov.h"
#include "multiscope/nodes/remote_stage.h"
#include "multiscope/sim/microscope.h"
#include "multiscope/track/teach.h"
#include "stage/emulator_process.h"
#include "stage_node_fixture.h"

namespace multiscope::testing {
namespace {

struct Emulated {
  std::string protocol, transport;
};
void PrintTo(const Emulated& e, std::ostream* os) { *os << e.protocol << " over " << e.transport; }

class StageNodeDeviceTest : public StageNodeTest, public ::testing::WithParamInterface<Emulated> {
 protected:
  // The emulator (not referenced, as after power-up) and a rig whose stage is it.
  void start_emulator() {
    const Emulated& e = GetParam();
    emulator_ = std::make_unique<EmulatorProcess>(e.protocol, dir_ / "emulator");
    std::string uri = e.protocol + ":" +
                      (e.transport == "tcp" ? "tcp://127.0.0.1:" + std::to_string(emulator_->tcp_port())
                                            : "serial://" + emulator_->link());
    if (e.protocol == "zaber") uri += "?um_per_step=0.1&axes=1:1,1:2,1:3&origin_um=2000,2000,0";
    auto j = nlohmann::json::parse(slurp(dir_ / "rig.json"));
    j["stage"]["driver"] = uri;
    std::ofstream(dir_ / "rig.json") << j.dump(2);
  }
  void TearDown() override {
    node_.reset();
    if (emulator_) {
      const auto s = emulator_->status();
      EXPECT_EQ(s.at("violations").get<long>(), 0) << s.at("last_violation").get<std::string>();
      EXPECT_EQ(s.at("worst_excursion").get<double>(), 0);
    }
    emulator_.reset();
    StageNodeTest::TearDown();
  }
  std::unique_ptr<EmulatorProcess> emulator_;
};

template <class T>
T get_within(std::future<T>& f, std::chrono::seconds s) {
  EXPECT_EQ(f.wait_for(s), std::future_status::ready);
  return f.get();
}

TEST_P(StageNodeDeviceTest, HomeThenTheSelectiveFieldOfViewCentresThePartThroughTheNodeAndTheDriver) {
  start_emulator();
  start_node();
  nodes::RemoteStage rs(client_options("vision", client_keys_), rig::rig_preset("paper").stage);
  stage::MoveRequest r;
  r.target = {100, 100, 0};
  auto f = rs.move_to(r);
  stage::MoveResult m = get_within(f, 30s);
  EXPECT_EQ(m.status, stage::MoveStatus::refused);  // not referenced yet
  EXPECT_NE(m.reason.find("home"), std::string::npos) << m.reason;
  f = rs.home();
  m = get_within(f, 60s);
  ASSERT_EQ(m.status, stage::MoveStatus::done) << m.reason << "\nnode log: " << node_log();

  const sim::MicroscopeSimulator sim(sim::optics_preset("paper"), sim::default_scene(5));
  const sim::PlacedPart& p0 = sim.scene().parts[0];
  const track::TargetModel model = track::teach_target(
      "IC", sim.render({0, 0}, 0), sim.true_views(),
      cv::RotatedRect(cv::Point2f(0, 0), cv::Size2f(float(p0.spec.length_um), float(p0.spec.width_um)),
                      float(-p0.angle_deg)),
      {p0.spec.length_um, p0.spec.width_um});
  sim::PlacedPart p = p0;
  p.x_um = 900, p.y_um = 600, p.angle_deg = 5;
  const sim::MicroscopeSimulator scene = sim.with_objects({p}, std::nullopt);
  control::ServoIO io;
  io.stage = &rs;
  uint64_t frame = 0;
  io.capture = [&] {
    const stage::StagePosition s = rs.position();
    return scene.render({s.x_um, s.y_um}, ++frame);
  };
  io.wait = [](double dt_s) { std::this_thread::sleep_for(std::chrono::duration<double>(dt_s)); };
  track::MultiViewTracker tracker(scene.true_views());
  const int id = tracker.add_target(model);
  const control::ServoResult res = control::center_target(tracker, id, 2, io);
  std::cout << "[ figures  ] through the stage node on the " << GetParam().protocol << " emulator ("
            << GetParam().transport << "): " << (res.succeeded ? "centred" : res.reason) << " after " << res.frames
            << " frames, residual " << res.residual_px << " px / " << res.residual_um << " um\n";
  EXPECT_TRUE(res.succeeded) << res.reason << "\nnode log: " << node_log();
  EXPECT_LE(res.residual_px, 0.5);
  // The controller itself sits under the part.
  const auto st = emulator_->status();
  const double scale = GetParam().protocol == "pi-gcs" ? 1000 : 0.1;
  const double offset = GetParam().protocol == "pi-gcs" ? 0 : 2000;
  EXPECT_NEAR(st["axes"][0]["position"].get<double>() * scale - offset, -900, 5) << st.dump();
  EXPECT_NEAR(st["axes"][1]["position"].get<double>() * scale - offset, -600, 5) << st.dump();
}

INSTANTIATE_TEST_SUITE_P(Emulators, StageNodeDeviceTest,
                         ::testing::Values(Emulated{"pi-gcs", "pty"}, Emulated{"zaber", "tcp"}),
                         [](const ::testing::TestParamInfo<Emulated>& i) {
                           return (i.param.protocol == "pi-gcs" ? std::string("pi_gcs") : i.param.protocol) + "_" +
                                  i.param.transport;
                         });

}  // namespace
}  // namespace multiscope::testing
