#include "multiscope/match/angle_range.h"

#include <gtest/gtest.h>

#include "multiscope/common/error.h"

namespace multiscope::match {
namespace {

TEST(AngleRange, ParsesRangesAndSingleAngles) {
  const AngleRange a = parse_angle_range("-180:180");
  EXPECT_DOUBLE_EQ(a.min_deg, -180);
  EXPECT_DOUBLE_EQ(a.max_deg, 180);
  EXPECT_TRUE(a.full_circle());
  const AngleRange b = parse_angle_range("12.5");
  EXPECT_DOUBLE_EQ(b.min_deg, 12.5);
  EXPECT_DOUBLE_EQ(b.max_deg, 12.5);
}

TEST(AngleRange, RejectsBadText) {
  for (const char* bad : {"", "abc", "1:", ":2", "10:5", "0:400", "nan:1", "1:2:3"})
    EXPECT_THROW(parse_angle_range(bad), InputError) << bad;
}

TEST(AngleRange, Covers) {
  EXPECT_TRUE(parse_angle_range("-180:180").covers(parse_angle_range("10:20")));
  EXPECT_TRUE(parse_angle_range("-10:30").covers(parse_angle_range("0:0")));
  EXPECT_FALSE(parse_angle_range("-10:30").covers(parse_angle_range("20:40")));
  EXPECT_TRUE(parse_angle_range("170:190").covers(parse_angle_range("-180:-175")));
}

TEST(AngleRange, Wraps) {
  EXPECT_DOUBLE_EQ(wrap_deg(190), -170);
  EXPECT_DOUBLE_EQ(wrap_deg(-180), 180);
  EXPECT_DOUBLE_EQ(wrap_deg(540), 180);
}

}  // namespace
}  // namespace multiscope::match
