// Stage URIs: every form the docs give, and a bad one is an InputError naming the part.
#include "multiscope/stage/stage_uri.h"

#include <gtest/gtest.h>

#include "multiscope/common/error.h"

namespace multiscope::stage {
namespace {

std::string error_of(const std::string& uri) {
  try {
    parse_stage_uri(uri);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StageUri, ReadsEveryDriverAndTransport) {
  EXPECT_EQ(parse_stage_uri("sim").driver, StageDriver::simulated);
  StageUri u = parse_stage_uri("pi-gcs:tcp://192.168.0.5");
  EXPECT_EQ(u.driver, StageDriver::pi_gcs);
  EXPECT_EQ(u.port.kind, PortAddress::Kind::tcp);
  EXPECT_EQ(u.port.host, "192.168.0.5");
  EXPECT_EQ(u.port.port, 50000);  // PI's default
  EXPECT_DOUBLE_EQ(u.reply_timeout_s, 2);
  u = parse_stage_uri("pi-gcs:serial:///dev/ttyUSB0?baud=115200&axes=A,B&um_per_unit=1");
  EXPECT_EQ(u.port.kind, PortAddress::Kind::serial);
  EXPECT_EQ(u.port.device, "/dev/ttyUSB0");
  EXPECT_EQ(u.port.baud, 115200);
  ASSERT_EQ(u.axes.size(), 2u);
  EXPECT_EQ(u.axes[1].pi_id, "B");
  EXPECT_DOUBLE_EQ(u.um_per_unit, 1);
  u = parse_stage_uri("zaber:serial:///dev/ttyUSB1?um_per_step=0.047625&axes=1:1,1:2,2&baud=9600");
  EXPECT_EQ(u.driver, StageDriver::zaber);
  EXPECT_EQ(u.port.baud, 9600);
  EXPECT_DOUBLE_EQ(u.um_per_step, 0.047625);
  ASSERT_EQ(u.axes.size(), 3u);
  EXPECT_EQ(u.axes[1].zaber_axis, 2);
  EXPECT_EQ(u.axes[2].zaber_device, 2);
  EXPECT_EQ(u.axes[2].zaber_axis, 1);
  u = parse_stage_uri("zaber:tcp://[::1]:55550?um_per_step=0.1&origin_um=2000,2000,0&timeout_s=0.5&margin_s=5");
  EXPECT_EQ(u.port.host, "::1");
  EXPECT_EQ(u.port.port, 55550);
  EXPECT_EQ(u.port.describe(), "tcp://[::1]:55550");
  EXPECT_DOUBLE_EQ(u.origin_um[1], 2000);
  EXPECT_DOUBLE_EQ(u.reply_timeout_s, 0.5);
  EXPECT_DOUBLE_EQ(u.move_margin_s, 5);
}

TEST(StageUri, ABadUriNamesThePartThatIsWrong) {
  const struct {
    const char* uri;
    const char* names;
  } cases[] = {
      {"", "unknown driver"},
      {"simulated", "unknown driver 'simulated'"},
      {"sim?x=1", "sim takes no"},
      {"pi-gcs", "needs a port"},
      {"pi-gcs:udp://host", "'udp://host' is not tcp://"},
      {"pi-gcs:tcp://", "needs a host"},
      {"pi-gcs:tcp://host:", "port after 'host:' is missing"},
      {"pi-gcs:tcp://host:99999", "port '99999'"},
      {"pi-gcs:tcp://host:50x", "port '50x'"},
      {"pi-gcs:serial://dev/ttyUSB0", "absolute device path"},
      {"pi-gcs:serial:///dev/ttyUSB0?baud=fast", "baud=fast"},
      {"pi-gcs:tcp://host?baud=9600", "baud applies to serial ports only"},
      {"pi-gcs:tcp://host?axes=1,2,3,4", "axes=1,2,3,4"},
      {"pi-gcs:tcp://host?axes=1,1", "named twice"},
      {"pi-gcs:tcp://host?axes=1,a b", "'a b'"},
      {"pi-gcs:tcp://host?um_per_step=1", "um_per_step applies to zaber"},
      {"pi-gcs:tcp://host?speed=3", "unknown option 'speed'"},
      {"pi-gcs:tcp://host?timeout_s=0", "timeout_s=0"},
      {"pi-gcs:tcp://host?timeout_s=2&timeout_s=3", "given twice"},
      {"pi-gcs:tcp://host?axes", "'axes' is not KEY=VALUE"},
      {"zaber:tcp://host?um_per_step=0.1", "needs a port"},
      {"zaber:serial:///dev/ttyUSB0", "needs um_per_step="},
      {"zaber:serial:///dev/ttyUSB0?um_per_step=-1", "um_per_step=-1"},
      {"zaber:serial:///dev/ttyUSB0?um_per_step=0.1&axes=1:0", "'1:0' is not DEVICE[:AXIS]"},
      {"zaber:serial:///dev/ttyUSB0?um_per_step=0.1&axes=x", "'x' is not DEVICE[:AXIS]"},
      {"zaber:serial:///dev/ttyUSB0?um_per_step=0.1&um_per_unit=1", "um_per_unit applies to pi-gcs"},
      {"zaber:serial:///dev/ttyUSB0?um_per_step=0.1&origin_um=1", "origin_um=1"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(c.uri);
    EXPECT_NE(e.find(c.names), std::string::npos) << c.uri << " -> " << e;
    EXPECT_NE(e.find(std::string("stage URI '") + c.uri + "'"), std::string::npos) << e;
  }
}

}  // namespace
}  // namespace multiscope::stage
