// Messaging benchmarks on loopback TCP. Targets (issue 6): command ->
// acknowledgement median <= 1 ms, telemetry publish -> subscriber median
// <= 2 ms. Each reports its median and p99 in microseconds and the ratio of
// the median to its target (below 1 meets it), beside a bare ZeroMQ round
// trip (no protobuf, no node, no CURVE) as the floor the node adds to.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "multiscope/net/curve_keys.h"
#include "multiscope/net/request_client.h"
#include "multiscope/net/telemetry.h"
#include "multiscope/nodes/stage_node.h"

namespace {

namespace net = multiscope::net;
namespace nodes = multiscope::nodes;
using Clock = std::chrono::steady_clock;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

void report(benchmark::State& st, const std::vector<double>& us, double target_us) {
  const double median = quantile(us, 0.5);
  st.counters["median_us"] = median;
  st.counters["p99_us"] = quantile(us, 0.99);
  st.counters["target_us"] = target_us;
  st.counters["median_over_target"] = median / target_us;
}

// A stage node with CURVE on a thread of its own, and an authorised client.
struct NodeOnThread {
  net::KeyPair server = net::make_key_pair(), client = net::make_key_pair();
  std::unique_ptr<nodes::StageNode> node;
  std::atomic<bool> stop{false};
  std::thread thread;
  explicit NodeOnThread(bool curve) {
    nodes::StageNodeOptions o;
    o.curve = curve;
    o.security.server_keys = server;
    o.security.authorised_client_keys = {client.public_z85};
    o.watchdog_ms = 60000;  // the benchmark starts moves and does not poll them
    node = std::make_unique<nodes::StageNode>(o);
    thread = std::thread([this] { node->run(stop); });
  }
  ~NodeOnThread() {
    stop = true;
    thread.join();
  }
  net::RequestClientOptions client_options(bool curve) const {
    net::RequestClientOptions c;
    c.endpoint = node->command_endpoint();
    c.curve = curve;
    c.client_keys = client;
    c.server_public_z85 = server.public_z85;
    return c;
  }
};

// state.range(0): 1 = CURVE, 0 = plain. range(1): 0 = heartbeat, 1 = absolute move.
void BM_Net_command_ack(benchmark::State& st) {
  const bool curve = st.range(0) == 1, move = st.range(1) == 1;
  NodeOnThread n(curve);
  zmq::context_t ctx(1);
  net::RequestClient c(ctx, n.client_options(curve));
  std::vector<double> us;
  int i = 0;
  for (auto _ : st) {
    net::pb::Envelope e;
    if (move) {
      e.mutable_move_to()->set_x_um((i++ % 2) ? 50 : -50);
    } else {
      e.mutable_heartbeat();
    }
    const auto t0 = Clock::now();
    const auto r = c.request(e);
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (!r || !r->ok()) {
      st.SkipWithError("no ok reply");
      break;
    }
  }
  report(st, us, 1000);
}
BENCHMARK(BM_Net_command_ack)->Args({1, 0})->Args({1, 1})->Args({0, 0})->Iterations(3000)->UseRealTime();

// The floor: one DEALER/ROUTER round trip of a few bytes, echoed by a thread.
void BM_Net_bare_zmq_round_trip(benchmark::State& st) {
  zmq::context_t ctx(1);
  zmq::socket_t router(ctx, zmq::socket_type::router);
  router.set(zmq::sockopt::linger, 0);
  router.bind("tcp://127.0.0.1:*");
  const std::string endpoint = router.get(zmq::sockopt::last_endpoint);
  std::atomic<bool> stop{false};
  std::thread echo([&] {
    while (!stop) {
      zmq::pollitem_t item{router.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, std::chrono::milliseconds(1)) == 0) continue;
      zmq::message_t id, body;
      (void)router.recv(id);
      (void)router.recv(body);
      router.send(id, zmq::send_flags::sndmore);
      router.send(body, zmq::send_flags::none);
    }
  });
  zmq::socket_t dealer(ctx, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::linger, 0);
  dealer.connect(endpoint);
  std::vector<double> us;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    dealer.send(zmq::str_buffer("ping"), zmq::send_flags::none);
    zmq::message_t m;
    (void)dealer.recv(m);
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  stop = true;
  echo.join();
  report(st, us, 1000);
}
BENCHMARK(BM_Net_bare_zmq_round_trip)->Iterations(3000)->UseRealTime();

// Telemetry: a stage position published and received by a subscriber over
// loopback TCP; range(0): 1 = CURVE-authenticated telemetry.
void BM_Net_telemetry_latency(benchmark::State& st) {
  const bool curve = st.range(0) == 1;
  zmq::context_t ctx(1);
  const net::KeyPair server = net::make_key_pair(), client = net::make_key_pair();
  std::unique_ptr<net::ZapHandler> zap;
  if (curve) zap = std::make_unique<net::ZapHandler>(ctx, std::set<std::string>{client.public_z85});
  net::PublisherOptions po;
  po.source = "bench";
  po.curve = curve;
  po.server_keys = server;
  net::Publisher pub(ctx, po);
  net::SubscriberOptions so;
  so.endpoint = pub.endpoint();
  so.curve = curve;
  so.client_keys = client;
  so.server_public_z85 = server.public_z85;
  net::Subscriber sub(ctx, so);
  // Wait until the subscription has reached the publisher.
  for (int i = 0; i < 500; ++i) {
    pub.publish("stage.position", {});
    if (sub.receive(std::chrono::milliseconds(10))) break;
  }
  while (sub.receive(std::chrono::milliseconds(20))) {
  }
  std::vector<double> us;
  for (auto _ : st) {
    net::pb::Telemetry t;
    t.mutable_stage_position()->set_x_um(12.5);
    const auto t0 = Clock::now();
    pub.publish("stage.position", t);
    const auto m = sub.receive(std::chrono::milliseconds(1000));
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (!m) {
      st.SkipWithError("telemetry lost");
      break;
    }
  }
  report(st, us, 2000);
}
BENCHMARK(BM_Net_telemetry_latency)->Arg(0)->Arg(1)->Iterations(3000)->UseRealTime();

}  // namespace
