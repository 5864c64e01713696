// The web node's pure parts: who may connect, and the black/white
// references written into a camera's pipeline text.
#include <gtest/gtest.h>

#include "multiscope/common/error.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/web/access.h"
#include "multiscope/web/levels_text.h"

namespace multiscope::web {

TEST(WebAccess, ParsesBindAddresses) {
  EXPECT_EQ(parse_bind_address("127.0.0.1:8080").port, 8080);
  EXPECT_EQ(parse_bind_address("0.0.0.0:0").host, "0.0.0.0");
  EXPECT_EQ(parse_bind_address(":9000").host, "127.0.0.1");
  EXPECT_EQ(parse_bind_address("[::1]:81").host, "::1");
  EXPECT_EQ(parse_bind_address("localhost").port, 8080);
  EXPECT_THROW(parse_bind_address("host:port"), InputError);
  EXPECT_THROW(parse_bind_address("host:99999"), InputError);
}

TEST(WebAccess, RemoteBindingNeedsALongToken) {
  EXPECT_NO_THROW(check_access_settings({"127.0.0.1", 8080}, ""));
  EXPECT_NO_THROW(check_access_settings({"::1", 8080}, ""));
  EXPECT_THROW(check_access_settings({"0.0.0.0", 8080}, ""), InputError);
  EXPECT_THROW(check_access_settings({"192.0.2.7", 8080}, "short"), InputError);
  EXPECT_NO_THROW(check_access_settings({"0.0.0.0", 8080}, "0123456789abcdef"));
}

TEST(WebAccess, FindsTheTokenCookieAmongOthers) {
  EXPECT_EQ(token_from_cookie("a=1; multiscope_token=secret; b=2"), "secret");
  EXPECT_EQ(token_from_cookie("multiscope_token=x"), "x");
  EXPECT_EQ(token_from_cookie("other_multiscope_token=x"), "");
  EXPECT_TRUE(tokens_equal("abc", "abc"));
  EXPECT_FALSE(tokens_equal("abc", "abd"));
  EXPECT_FALSE(tokens_equal("abc", "abcd"));
  EXPECT_FALSE(tokens_equal("", "a"));
}

TEST(WebLevels, ReadsTheReferencesOfThePaperCameras) {
  const auto l = levels_in_pipeline("levels:black=30,white=150|open:3");
  ASSERT_TRUE(l);
  EXPECT_EQ(l->black, 30);
  EXPECT_EQ(l->white, 150);
  EXPECT_EQ(levels_in_pipeline("levels:black=30,white=0")->white, 255);  // white=0: no white reference
  EXPECT_FALSE(levels_in_pipeline("levels:auto,low=1,high=99"));
  EXPECT_FALSE(levels_in_pipeline("open:3"));
  EXPECT_FALSE(levels_in_pipeline(""));
}

TEST(WebLevels, ReplacesOnlyTheLevelsStepAndTheResultParses) {
  EXPECT_EQ(with_levels("levels:black=30,white=150|open:3", {60, 200}), "levels:black=60,white=200|open:3");
  EXPECT_EQ(with_levels("open:3|open:3", {10, 240}), "levels:black=10,white=240|open:3|open:3");
  EXPECT_EQ(with_levels("", {0, 255}), "levels:black=0,white=255");
  EXPECT_EQ(with_levels("levels|open:3", {5, 99}), "levels:black=5,white=99|open:3");
  EXPECT_NO_THROW(filter::Pipeline::parse(with_levels("levels:black=30,white=0|open:3", {12, 130})));
  EXPECT_THROW(with_levels("open:3", {100, 100}), InputError);
  EXPECT_THROW(with_levels("open:3", {-1, 100}), InputError);
  EXPECT_THROW(with_levels("open:3", {0, 256}), InputError);
}

}  // namespace multiscope::web
