// The stage node as a real process on loopback: moves, CURVE refusal,
// garbage, dedup, restart, watchdog, travel limits, clean exit.
#include <random>

#include "stage_node_fixture.h"

namespace multiscope::testing {
namespace {

TEST_F(StageNodeTest, MoveRoundTripReachesTheTargetAndPublishesIt) {
  start_node();
  net::SubscriberOptions so;
  so.endpoint = telemetry_;
  so.topics = {"stage."};
  net::Subscriber sub(context_, so);
  auto c = client();
  const auto accepted = c->request(move_to(120.5, -80.25));
  ASSERT_TRUE(accepted);
  ASSERT_TRUE(accepted->ok()) << accepted->reason();
  EXPECT_EQ(accepted->move().state(), pb::MOVING);
  const pb::MoveCompletion done = wait_move(*c, accepted->command_id());
  EXPECT_EQ(done.state(), pb::DONE) << done.reason();
  EXPECT_NEAR(done.position().x_um(), 120.5, 0.01);
  EXPECT_NEAR(done.position().y_um(), -80.25, 0.01);
  const pb::StagePosition p = position(*c);
  EXPECT_NEAR(p.x_um(), 120.5, 0.01);
  EXPECT_FALSE(p.moving());
  // Telemetry: the position arrives at the subscriber, in order.
  std::uint64_t last_sequence = 0;
  bool saw_target = false;
  for (int i = 0; i < 500 && !saw_target; ++i) {
    const auto m = sub.receive(5s);
    ASSERT_TRUE(m) << "no telemetry";
    EXPECT_EQ(m->message.source(), "stage");
    EXPECT_GT(m->message.sequence(), last_sequence);
    last_sequence = m->message.sequence();
    if (m->topic == "stage.position" && std::abs(m->message.stage_position().x_um() - 120.5) < 0.01 &&
        !m->message.stage_position().moving())
      saw_target = true;
  }
  EXPECT_TRUE(saw_target);
}

TEST_F(StageNodeTest, UnauthorisedClientGetsNoReplyAndDoesNotMoveTheStage) {
  start_node();
  {
    auto o = client_options("intruder", intruder_keys_);
    o.timeout = 1500ms;
    o.attempts = 2;
    net::RequestClient intruder(context_, o);
    EXPECT_FALSE(intruder.request(move_to(500, 500)));
  }
  {
    // No CURVE at all: the handshake fails on the mechanism.
    auto o = client_options("plain", client_keys_);
    o.curve = false;
    o.timeout = 1500ms;
    o.attempts = 1;
    net::RequestClient plain(context_, o);
    EXPECT_FALSE(plain.request(move_to(500, 500)));
  }
  auto c = client();
  const pb::StagePosition p = position(*c);
  EXPECT_DOUBLE_EQ(p.x_um(), 0);
  EXPECT_DOUBLE_EQ(p.y_um(), 0);
  EXPECT_FALSE(p.moving());
  EXPECT_NE(node_log().find("not an authorised client key"), std::string::npos) << node_log();
  EXPECT_NE(node_log().find(intruder_keys_.public_z85), std::string::npos);
}

TEST_F(StageNodeTest, GarbageOversizedAndWrongVersionGetErrorRepliesAndTheNodeServesOn) {
  start_node();
  zmq::socket_t raw(context_, zmq::socket_type::dealer);
  raw.set(zmq::sockopt::linger, 0);
  raw.set(zmq::sockopt::curve_serverkey, stage_keys_.public_z85);
  raw.set(zmq::sockopt::curve_publickey, client_keys_.public_z85);
  raw.set(zmq::sockopt::curve_secretkey, client_keys_.secret_z85);
  raw.connect(commands_);
  auto exchange = [&](const std::string& bytes) -> std::optional<pb::Reply> {
    raw.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
    raw.send(zmq::buffer(bytes), zmq::send_flags::none);
    zmq::pollitem_t item{raw.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(5000)) == 0) return std::nullopt;
    std::vector<zmq::message_t> frames;
    bool more = true;
    while (more) {
      zmq::message_t m;
      (void)raw.recv(m);
      more = m.more();
      frames.push_back(std::move(m));
    }
    pb::Reply r;
    EXPECT_TRUE(r.ParseFromArray(frames.back().data(), int(frames.back().size())));
    return r;
  };
  std::mt19937 rng(7);
  std::string garbage(300, '\0');
  for (char& ch : garbage) ch = char(rng());
  garbage[0] = char(0xff);  // an invalid field tag: certainly not an Envelope
  auto r = exchange(garbage);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok());
  EXPECT_EQ(r->code(), pb::MALFORMED);

  r = exchange(std::string(net::kMaxMessageBytes + 1, 'x'));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code(), pb::OVERSIZED);
  EXPECT_NE(r->reason().find(std::to_string(net::kMaxMessageBytes)), std::string::npos);

  pb::Envelope future = move_to(10, 10);
  future.set_version(net::kProtocolVersion + 1);
  future.set_command_id("from-the-future");
  r = exchange(net::serialize(future));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code(), pb::UNSUPPORTED_VERSION);
  EXPECT_EQ(r->command_id(), "from-the-future");

  pb::Envelope empty;
  empty.set_version(net::kProtocolVersion);
  empty.set_command_id("no-payload");
  r = exchange(net::serialize(empty));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code(), pb::UNKNOWN_PAYLOAD);

  pb::Envelope anonymous = move_to(10, 10);
  anonymous.set_version(net::kProtocolVersion);
  r = exchange(net::serialize(anonymous));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code(), pb::MISSING_COMMAND_ID);

  r = exchange("");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code(), pb::MALFORMED);

  // Above ZMQ_MAXMSGSIZE libzmq drops the connection before the node sees it.
  EXPECT_FALSE(exchange(std::string(net::kZmqMaxMessageBytes + 1, 'x')));

  // None of it moved the stage, and the node still serves a new client.
  auto c = client();
  pb::StagePosition p = position(*c);
  EXPECT_DOUBLE_EQ(p.x_um(), 0);
  const auto accepted = c->request(move_to(-40, 25));
  ASSERT_TRUE(accepted && accepted->ok());
  EXPECT_EQ(wait_move(*c, accepted->command_id()).state(), pb::DONE);
  const std::string log = node_log();
  EXPECT_NE(log.find("MALFORMED"), std::string::npos) << log;
  EXPECT_NE(log.find("OVERSIZED"), std::string::npos);
  EXPECT_NE(log.find("UNSUPPORTED_VERSION"), std::string::npos);
}

TEST_F(StageNodeTest, TheSameCommandIdTwiceMovesOnce) {
  start_node();
  auto c = client();
  pb::Envelope e = move_by(200, 0);
  e.set_command_id("move-once");
  const auto first = c->request(e);
  ASSERT_TRUE(first && first->ok());
  EXPECT_FALSE(first->duplicate());
  EXPECT_EQ(wait_move(*c, "move-once").state(), pb::DONE);
  const auto again = c->request(e);
  ASSERT_TRUE(again && again->ok());
  EXPECT_TRUE(again->duplicate());
  EXPECT_EQ(again->move().move_command_id(), "move-once");
  // A second execution would be moving now, towards x = 400.
  const pb::StagePosition p = position(*c);
  EXPECT_FALSE(p.moving());
  EXPECT_NEAR(p.x_um(), 200, 0.01);
}

TEST_F(StageNodeTest, AClientThatRetriesAfterTheNodeRestartedDoesNotMoveTheStageTwice) {
  start_node();
  // The restarted node must come back on the same ports.
  write_rig(commands_, telemetry_);
  auto c = client();
  pb::Envelope e = move_by(600, 0, 500);  // 1.2 s of travel
  e.set_command_id("interrupted-move");
  const auto first = c->request(e);
  ASSERT_TRUE(first && first->ok());
  // Kill it mid-move (no clean shutdown).
  double x_before_kill = 0;
  for (int i = 0; i < 1000; ++i) {
    x_before_kill = position(*c).x_um();
    if (x_before_kill > 100) break;
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_GT(x_before_kill, 100);
  ASSERT_LT(x_before_kill, 600);
  node_->signal(SIGKILL);
  ASSERT_TRUE(node_->wait_exit(10s));

  // The client retries the same command while the node is down and after it is back.
  auto o = client_options("test", client_keys_);
  o.timeout = 500ms;
  o.attempts = 120;
  net::RequestClient retrying(context_, o);
  std::optional<pb::Reply> retried;
  std::thread t([&] { retried = retrying.request(e); });
  std::this_thread::sleep_for(300ms);  // let the first attempts fail
  start_node();
  t.join();
  ASSERT_TRUE(retried);
  EXPECT_TRUE(retried->ok());
  EXPECT_TRUE(retried->duplicate());
  auto c2 = client();
  const pb::StagePosition p = position(*c2);
  EXPECT_FALSE(p.moving());
  // The node came back where the stage was (saved at 50 Hz: within one period
  // of travel) and did not run the relative move again.
  EXPECT_GE(p.x_um(), 0);
  EXPECT_LT(p.x_um(), 600);
  EXPECT_NEAR(p.x_um(), x_before_kill, 100);
  const auto status = c2->request(move_status("interrupted-move"));
  ASSERT_TRUE(status);
  EXPECT_EQ(status->code(), pb::UNKNOWN_MOVE);
}

TEST_F(StageNodeTest, TheWatchdogStopsAMoveWhenTheClientGoesSilent) {
  start_node();
  net::SubscriberOptions so;
  so.endpoint = telemetry_;
  so.topics = {"stage.watchdog", "stage.move"};
  net::Subscriber sub(context_, so);
  std::this_thread::sleep_for(200ms);  // a subscription takes a moment to reach the publisher
  auto c = client("silent");
  const auto accepted = c->request(move_to(2000, 0, 500));  // 4 s of travel
  ASSERT_TRUE(accepted && accepted->ok());
  // Say nothing; the node must stop the stage and say why.
  std::optional<net::TelemetryMessage> watchdog;
  for (int i = 0; i < 100 && !watchdog; ++i) {
    auto m = sub.receive(10s);
    ASSERT_TRUE(m) << "no watchdog telemetry";
    if (m->topic == "stage.watchdog") watchdog = m;
  }
  ASSERT_TRUE(watchdog);
  EXPECT_EQ(watchdog->message.watchdog_stop().client(), "silent");
  EXPECT_EQ(watchdog->message.watchdog_stop().move_command_id(), accepted->command_id());
  EXPECT_DOUBLE_EQ(watchdog->message.watchdog_stop().timeout_ms(), 200);
  EXPECT_GT(watchdog->message.watchdog_stop().silent_ms(), 200);
  auto observer = client("observer");
  const auto status = observer->request(move_status(accepted->command_id()));
  ASSERT_TRUE(status && status->ok());
  EXPECT_EQ(status->move().state(), pb::STOPPED);
  EXPECT_NE(status->move().reason().find("watchdog"), std::string::npos) << status->move().reason();
  const pb::StagePosition p = position(*observer);
  EXPECT_FALSE(p.moving());
  EXPECT_LT(p.x_um(), 2000);
  EXPECT_NE(node_log().find("watchdog"), std::string::npos);
}

TEST_F(StageNodeTest, AClientThatKeepsTalkingIsNotStoppedByTheWatchdog) {
  start_node();
  auto c = client("talkative");
  const auto accepted = c->request(move_to(0, 700, 500));  // 1.4 s, far longer than the watchdog
  ASSERT_TRUE(accepted && accepted->ok());
  const pb::MoveCompletion done = wait_move(*c, accepted->command_id());  // polls every 20 ms
  EXPECT_EQ(done.state(), pb::DONE) << done.reason();
  EXPECT_NEAR(done.position().y_um(), 700, 0.01);
}

TEST_F(StageNodeTest, TheStageNeverLeavesItsTravel) {
  start_node();
  auto c = client();
  const auto edge = c->request(move_to(2450, 0));
  ASSERT_TRUE(edge && edge->ok());
  ASSERT_EQ(wait_move(*c, edge->command_id()).state(), pb::DONE);
  const auto outside = c->request(move_by(100, 0));  // to 2550, past +2500
  ASSERT_TRUE(outside);
  EXPECT_FALSE(outside->ok());
  EXPECT_EQ(outside->code(), pb::REFUSED);
  EXPECT_NE(outside->reason().find("outside the travel"), std::string::npos) << outside->reason();
  const auto too_fast = c->request(move_to(0, 0, 5000));
  ASSERT_TRUE(too_fast);
  EXPECT_EQ(too_fast->code(), pb::REFUSED);
  EXPECT_NE(too_fast->reason().find("above the limit"), std::string::npos) << too_fast->reason();
  pb::Envelope v;
  v.mutable_set_velocity()->set_speed_um_s(1500);
  const auto fast_setting = c->request(v);
  ASSERT_TRUE(fast_setting);
  EXPECT_EQ(fast_setting->code(), pb::REFUSED);
  const auto status = c->request(move_status(outside->command_id()));
  ASSERT_TRUE(status && status->ok());
  EXPECT_EQ(status->move().state(), pb::MOVE_REFUSED);
  const pb::StagePosition p = position(*c);
  EXPECT_NEAR(p.x_um(), 2450, 0.01);
  EXPECT_FALSE(p.moving());
}

TEST_F(StageNodeTest, StopsAMoveOnRequestAndExitsCleanlyOnSigterm) {
  start_node();
  auto c = client();
  const auto accepted = c->request(move_to(-2000, 0, 500));
  ASSERT_TRUE(accepted && accepted->ok());
  pb::Envelope stop;
  stop.mutable_stop()->set_reason("test");
  const auto stopped = c->request(stop);
  ASSERT_TRUE(stopped && stopped->ok());
  const pb::MoveCompletion m = wait_move(*c, accepted->command_id());
  EXPECT_EQ(m.state(), pb::STOPPED);
  EXPECT_NE(m.reason().find("stop from client 'test': test"), std::string::npos) << m.reason();
  node_->signal(SIGTERM);
  const auto code = node_->wait_exit(20s);
  ASSERT_TRUE(code);
  EXPECT_EQ(*code, 0);
}

}  // namespace
}  // namespace multiscope::testing
