#pragma once
// A stage node process on loopback with CURVE keys made by `multiscope keys`:
// one authorised client and one key pair that is not listed (the intruder).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/cli_runner.h"
#include "multiscope/net/curve_keys.h"
#include "multiscope/net/request_client.h"
#include "multiscope/net/telemetry.h"
#include "multiscope/rig/rig_config.h"
#include "node_process.h"

namespace multiscope::testing {

namespace pb = net::pb;
using namespace std::chrono_literals;

class StageNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("multiscope-net-") + info->name() + "-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    for (const char* name : {"stage", "client", "intruder"}) {
      const CliResult r = run_cli({"keys", "--out", (dir_ / "keys").string(), "--name", name, "--json"}, dir_);
      ASSERT_EQ(r.code, 0) << r.err;
      const auto j = nlohmann::json::parse(r.out);
      ASSERT_TRUE(j.at("curve_available").get<bool>());
    }
    stage_keys_ = net::load_key_file((dir_ / "keys/stage.key").string());
    client_keys_ = net::load_key_file((dir_ / "keys/client.key").string());
    intruder_keys_ = net::load_key_file((dir_ / "keys/intruder.key").string());
    write_rig("tcp://127.0.0.1:*", "tcp://127.0.0.1:*");
  }
  void TearDown() override {
    node_.reset();
    std::filesystem::remove_all(dir_);
  }

  void write_rig(const std::string& commands, const std::string& telemetry, const std::string& preset = "paper") {
    auto j = nlohmann::json::parse(rig::rig_to_json_text(rig::rig_preset(preset)));
    j["network"]["stage"] = commands;
    j["network"]["stage_telemetry"] = telemetry;
    j["network"]["security"] = {{"server_secret_key_file", "keys/stage.key"},
                                {"server_public_key", stage_keys_.public_z85},
                                {"client_secret_key_file", "keys/client.key"},
                                {"authorized_client_keys", {client_keys_.public_z85}}};
    std::ofstream(dir_ / "rig.json") << j.dump(2);
  }

  // Starts the node and reads its endpoints from its --json start-up line.
  void start_node(const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args{
        "node", "stage", "--rig", (dir_ / "rig.json").string(), "--state", (dir_ / "state").string(), "--json"};
    args.insert(args.end(), extra.begin(), extra.end());
    node_ = std::make_unique<NodeProcess>(args, dir_ / "node-stderr.txt");
    ASSERT_TRUE(node_->started());
    const auto line = node_->read_line(30s);
    ASSERT_TRUE(line) << "the stage node printed no endpoints; stderr: " << slurp(dir_ / "node-stderr.txt");
    const auto j = nlohmann::json::parse(*line);
    commands_ = j.at("commands").get<std::string>();
    telemetry_ = j.at("telemetry").get<std::string>();
    ASSERT_EQ(j.at("server_public_key").get<std::string>(), stage_keys_.public_z85);
    ASSERT_TRUE(j.at("curve").get<bool>());
  }

  net::RequestClientOptions client_options(const std::string& name, const net::KeyPair& keys) const {
    net::RequestClientOptions o;
    o.endpoint = commands_;
    o.client_name = name;
    o.curve = true;
    o.client_keys = keys;
    o.server_public_z85 = stage_keys_.public_z85;
    o.timeout = 3000ms;  // generous: the machine may be busy
    o.attempts = 3;
    return o;
  }
  std::unique_ptr<net::RequestClient> client(const std::string& name = "test") {
    return std::make_unique<net::RequestClient>(context_, client_options(name, client_keys_));
  }

  static pb::Envelope move_to(double x_um, double y_um, double speed_um_s = 0) {
    pb::Envelope e;
    e.mutable_move_to()->set_x_um(x_um);
    e.mutable_move_to()->set_y_um(y_um);
    e.mutable_move_to()->set_speed_um_s(speed_um_s);
    return e;
  }
  static pb::Envelope move_by(double dx_um, double dy_um, double speed_um_s = 0) {
    pb::Envelope e;
    e.mutable_move_by()->set_dx_um(dx_um);
    e.mutable_move_by()->set_dy_um(dy_um);
    e.mutable_move_by()->set_speed_um_s(speed_um_s);
    return e;
  }
  static pb::Envelope get_position() {
    pb::Envelope e;
    e.mutable_get_position();
    return e;
  }
  static pb::Envelope move_status(const std::string& id) {
    pb::Envelope e;
    e.mutable_get_move_status()->set_move_command_id(id);
    return e;
  }

  pb::StagePosition position(net::RequestClient& c) {
    const auto r = c.request(get_position());
    EXPECT_TRUE(r && r->ok() && r->has_position());
    return r ? r->position() : pb::StagePosition{};
  }

  // Polls the move's status (which also keeps the watchdog quiet) until it ends.
  pb::MoveCompletion wait_move(net::RequestClient& c, const std::string& id, std::chrono::seconds deadline = 30s) {
    const auto until = std::chrono::steady_clock::now() + deadline;
    while (std::chrono::steady_clock::now() < until) {
      const auto r = c.request(move_status(id));
      if (r && r->ok() && r->move().state() != pb::MOVING) return r->move();
      std::this_thread::sleep_for(20ms);
    }
    ADD_FAILURE() << "move " << id << " did not end";
    return {};
  }

  std::string node_log() const { return slurp(dir_ / "node-stderr.txt"); }

  std::filesystem::path dir_;
  net::KeyPair stage_keys_, client_keys_, intruder_keys_;
  std::unique_ptr<NodeProcess> node_;
  std::string commands_, telemetry_;
  zmq::context_t context_{1};
};

}  // namespace multiscope::testing
