#include "multiscope/camera/aravis_uri.h"

#include <gtest/gtest.h>

#include "multiscope/common/error.h"

namespace multiscope::camera {
namespace {

std::string error_of(const std::string& uri) {
  try {
    parse_aravis_uri(uri);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(AravisUri, EveryOptionIsParsed) {
  const AravisOptions o = parse_aravis_uri(
      "aravis:Aravis-Fake-GV01?width=640&height=480&offset_x=8&offset_y=4&pixel_format=BayerRG8&exposure_us=2500.5"
      "&gain=1.5&fps=30&trigger=software&packet_size=9000&timeout_s=0.5&buffers=4&BinningHorizontal=2");
  EXPECT_EQ(o.device_id, "Aravis-Fake-GV01");
  EXPECT_EQ(o.width_px, 640);
  EXPECT_EQ(o.height_px, 480);
  EXPECT_EQ(o.offset_x_px, 8);
  EXPECT_EQ(o.offset_y_px, 4);
  EXPECT_EQ(o.pixel_format, "BayerRG8");
  EXPECT_DOUBLE_EQ(*o.exposure_us, 2500.5);
  EXPECT_DOUBLE_EQ(*o.gain, 1.5);
  EXPECT_DOUBLE_EQ(*o.fps, 30);
  EXPECT_EQ(o.trigger, Trigger::software);
  EXPECT_EQ(o.packet_size, 9000);
  EXPECT_DOUBLE_EQ(o.timeout_s, 0.5);
  EXPECT_EQ(o.buffers, 4);
  ASSERT_EQ(o.features.size(), 1u);
  EXPECT_EQ(o.features[0], std::make_pair(std::string("BinningHorizontal"), std::string("2")));
}

TEST(AravisUri, DefaultsLeaveTheCameraAloneButForTriggerAndPacketSize) {
  const AravisOptions o = parse_aravis_uri("aravis:192.168.1.20");
  EXPECT_EQ(o.device_id, "192.168.1.20");
  EXPECT_FALSE(o.width_px || o.height_px || o.pixel_format || o.exposure_us || o.gain || o.fps || o.packet_size);
  EXPECT_EQ(o.trigger, Trigger::off);
  EXPECT_EQ(parse_aravis_uri("aravis:x?packet_size=auto").packet_size, 0);
  EXPECT_EQ(parse_aravis_uri("aravis:x?trigger=line0").trigger, Trigger::line0);
  EXPECT_EQ(parse_aravis_uri("aravis:x?").device_id, "x");
}

TEST(AravisUri, BadOptionsAreNamed) {
  EXPECT_NE(error_of("aravis:").find("no device id"), std::string::npos);
  EXPECT_NE(error_of("aravis:?width=3").find("no device id"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?colour=red").find("unknown option 'colour'"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?width=abc").find("width=abc: not an integer"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?width=0").find("width=0: must be within 1..65536"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?width=12px").find("not an integer"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?exposure_us=-3").find("must be positive"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?exposure_us=nan").find("not a number"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?gain=-1").find("must be 0 or more"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?trigger=line1").find("use off, software or line0"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?packet_size=100").find("576..65535"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?width=10&width=20").find("width: given twice"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?width").find("expected option=value"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?Gain=").find("Gain: no value"), std::string::npos);
  EXPECT_NE(error_of("aravis:x?buffers=1").find("2..256"), std::string::npos);
  // Each message names the URI it is about.
  EXPECT_EQ(error_of("aravis:cam?fps=0").rfind("aravis:cam?fps=0: ", 0), 0u);
}

}  // namespace
}  // namespace multiscope::camera
