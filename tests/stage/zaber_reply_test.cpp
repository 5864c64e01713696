// The Zaber ASCII message parser and formatter (pure functions): replies,
// info, alerts, message ids, checksums, flags and rejection reasons.
#include "multiscope/stage/zaber_reply.h"

#include <gtest/gtest.h>

#include "multiscope/stage/controller.h"

namespace multiscope::stage {
namespace {

TEST(ZaberReply, ReadsRepliesInfoAndAlerts) {
  ZaberMessage m = parse_zaber_message("@01 2 OK BUSY -- 12345\r");
  EXPECT_EQ(m.type, '@');
  EXPECT_EQ(m.device, 1);
  EXPECT_EQ(m.axis, 2);
  EXPECT_EQ(m.id, -1);
  EXPECT_TRUE(m.ok);
  EXPECT_TRUE(m.busy);
  EXPECT_EQ(m.flag, "--");
  EXPECT_EQ(m.data, "12345");
  m = parse_zaber_message("@03 1 07 RJ IDLE WR BADDATA");
  EXPECT_EQ(m.id, 7);
  EXPECT_FALSE(m.ok);
  EXPECT_FALSE(m.busy);
  EXPECT_EQ(m.flag, "WR");
  EXPECT_EQ(m.data, "BADDATA");
  m = parse_zaber_message("@01 0 OK IDLE -- 10 20 30");
  EXPECT_EQ(m.data, "10 20 30");
  m = parse_zaber_message("!01 1 IDLE FS");
  EXPECT_EQ(m.type, '!');
  EXPECT_EQ(m.flag, "FS");
  m = parse_zaber_message("#01 0 07 some help text");
  EXPECT_EQ(m.type, '#');
  EXPECT_EQ(m.id, 7);
  EXPECT_EQ(m.data, "some help text");
}

TEST(ZaberReply, ChecksAChecksum) {
  // "01 1 OK IDLE -- 0": the sum of its characters, two's complement of the low byte.
  const std::string body = "@01 1 OK IDLE -- 0";
  unsigned sum = 0;
  for (size_t i = 1; i < body.size(); ++i) sum += static_cast<unsigned char>(body[i]);
  char cs[4];
  std::snprintf(cs, sizeof cs, "%02X", (256 - (sum & 0xff)) & 0xff);
  EXPECT_EQ(parse_zaber_message(body + ":" + cs).data, "0");
  EXPECT_THROW(parse_zaber_message(body + ":00"), GarbledReply);
}

TEST(ZaberReply, GarbledLinesAreGarbledReplies) {
  for (const char* bad : {"", "garbage", "@", "@xx 1 OK IDLE -- 0", "@01 1 MAYBE IDLE -- 0", "@01 1 OK SLEEPY -- 0",
                          "@01 1 OK IDLE", "@01 1 OK IDLE f- 0", "!01 1 OK", "#&%\x7f garbage ~~ =?"})
    EXPECT_THROW(parse_zaber_message(bad), GarbledReply) << bad;
}

TEST(ZaberReply, FormatsCommandsAndNamesFlagsAndReasons) {
  EXPECT_EQ(format_zaber_command(1, 2, 7, "move abs 100"), "/1 2 07 move abs 100\n");
  EXPECT_EQ(format_zaber_command(1, 0, -1, ""), "/1 0\n");
  EXPECT_TRUE(zaber_flag_is_fault("FS"));
  EXPECT_FALSE(zaber_flag_is_fault("WR"));
  EXPECT_EQ(zaber_flag_text("FS"), "FS (stalled and stopped)");
  EXPECT_NE(zaber_flag_text("WR").find("home"), std::string::npos);
  EXPECT_NE(zaber_flag_text("FX").find("a fault"), std::string::npos);
  EXPECT_NE(zaber_rejection_text("DRIVERDISABLED").find("driver is disabled"), std::string::npos);
  EXPECT_NE(zaber_rejection_text("BADCOMMAND").find("does not know the command"), std::string::npos);
}

}  // namespace
}  // namespace multiscope::stage
