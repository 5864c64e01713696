// The PI GCS reply parsers (pure functions): multi-line replies, axis values,
// error codes, the motion mask, and garbled text as GarbledReply.
#include "multiscope/stage/pi_gcs_reply.h"

#include <gtest/gtest.h>

#include "multiscope/stage/controller.h"

namespace multiscope::stage {
namespace {

TEST(PiGcsReply, EveryLineButTheLastEndsInASpace) {
  EXPECT_TRUE(gcs_line_continues("1=0.5 "));
  EXPECT_TRUE(gcs_line_continues("1=0.5 \r"));
  EXPECT_FALSE(gcs_line_continues("3=0.5"));
  EXPECT_FALSE(gcs_line_continues(""));
}

TEST(PiGcsReply, ReadsAxisValuesFlagsAndIds) {
  const std::vector<std::string> pos = {"1=12.345 ", "2=-0.000100 ", "3=4"};
  const auto v = parse_gcs_axis_numbers(pos, {"1", "2", "3"});
  EXPECT_DOUBLE_EQ(v.at("1"), 12.345);
  EXPECT_DOUBLE_EQ(v.at("2"), -0.0001);
  EXPECT_DOUBLE_EQ(v.at("3"), 4);
  const auto f = parse_gcs_axis_flags({"A=1 ", "B=0"}, {"A", "B"});
  EXPECT_TRUE(f.at("A"));
  EXPECT_FALSE(f.at("B"));
  EXPECT_EQ(parse_gcs_axis_ids({"1 ", "2 ", "3"}), (std::vector<std::string>{"1", "2", "3"}));
  EXPECT_EQ(parse_gcs_error("0"), 0);
  EXPECT_EQ(parse_gcs_error("10 "), 10);
  EXPECT_EQ(parse_gcs_error("-1001"), -1001);
  EXPECT_EQ(parse_gcs_motion_mask("0"), 0u);
  EXPECT_EQ(parse_gcs_motion_mask("7"), 7u);
  EXPECT_EQ(parse_gcs_motion_mask("0x1A"), 26u);
}

TEST(PiGcsReply, GarbledTextIsAGarbledReplyNamingIt) {
  EXPECT_THROW(parse_gcs_axis_numbers({"1=abc"}, {"1"}), GarbledReply);
  EXPECT_THROW(parse_gcs_axis_numbers({"1=1.0x"}, {"1"}), GarbledReply);
  EXPECT_THROW(parse_gcs_axis_numbers({"1=nan"}, {"1"}), GarbledReply);
  EXPECT_THROW(parse_gcs_axis_numbers({"garbage"}, {"1"}), GarbledReply);
  EXPECT_THROW(parse_gcs_axis_numbers({"=5"}, {"1"}), GarbledReply);
  EXPECT_THROW(parse_gcs_axis_numbers({"1=5"}, {"1", "2"}), GarbledReply);  // an axis missing
  EXPECT_THROW(parse_gcs_axis_flags({"1=2"}, {"1"}), GarbledReply);
  EXPECT_THROW(parse_gcs_axis_ids({"#&%"}), GarbledReply);
  EXPECT_THROW(parse_gcs_axis_ids({}), GarbledReply);
  EXPECT_THROW(parse_gcs_error("E5"), GarbledReply);
  EXPECT_THROW(parse_gcs_error(""), GarbledReply);
  EXPECT_THROW(parse_gcs_motion_mask("zz"), GarbledReply);
  try {
    parse_gcs_axis_numbers({"1=\x7f\x01junk"}, {"1"});
  } catch (const GarbledReply& e) {
    EXPECT_NE(std::string(e.what()).find("not a number"), std::string::npos) << e.what();
  }
}

TEST(PiGcsReply, ErrorsHavePisMeaning) {
  EXPECT_EQ(pi_error_text(7), "PI error 7 (Position out of limits)");
  EXPECT_NE(pi_error_meaning(5).find("unreferenced axis"), std::string::npos);
  EXPECT_NE(pi_error_meaning(10).find("stopped"), std::string::npos);
  EXPECT_NE(pi_error_meaning(15).find("axis identifier"), std::string::npos);
  EXPECT_NE(pi_error_meaning(424242).find("does not know"), std::string::npos);
}

}  // namespace
}  // namespace multiscope::stage
