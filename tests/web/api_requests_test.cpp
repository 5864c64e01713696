// The web API's requests read from their text (web/api_requests.h): what
// each route accepts, and the clear error for what it does not, including
// the inputs the fuzzer (fuzz/fuzz_web_api.cpp) found crashing.
#include "multiscope/web/api_requests.h"

#include <gtest/gtest.h>

#include "multiscope/common/error.h"

namespace multiscope::web {

TEST(WebApiRequests, ReadsEachRoutesBody) {
  EXPECT_EQ(parse_jog(R"({"dx_um": 10, "dy_um": -2.5})").dy_um, -2.5);
  EXPECT_EQ(parse_jog("").dx_um, 0);
  EXPECT_EQ(parse_move_to(R"({"x_um": 100, "y_um": 50})").x_um, 100);
  EXPECT_EQ(parse_stop_reason(""), "stop from the web page");
  EXPECT_EQ(parse_stop_reason(R"({"reason": "operator"})"), "operator");
  EXPECT_EQ(parse_levels(R"({"black": 20, "white": 220})").white, 220);
  const CenterRequest c = parse_center(R"({"part": "IC", "view": 2, "x_px": 320, "y_px": 240})", 3);
  EXPECT_EQ(c.part, "IC");
  EXPECT_EQ(c.view, 2);
  EXPECT_EQ(c.y_px, 240);
  EXPECT_EQ(parse_focus_part(R"({"part": "IC"})"), "IC");
  const AssembleRequest a = parse_assemble(
      R"({"part": "IC", "view": 0, "x_px": 10, "y_px": 20, "goal_view": 1, "goal_x_px": 30, "goal_y_px": 40,
          "angle_deg": -45})",
      3);
  EXPECT_EQ(a.part.part, "IC");
  EXPECT_EQ(a.part.y_px, 20);
  EXPECT_EQ(a.goal_view, 1);
  EXPECT_EQ(a.goal_x_px, 30);
  EXPECT_EQ(a.angle_deg, -45);
  EXPECT_TRUE(a.site.empty());
  EXPECT_EQ(parse_assemble(R"({"part": "IC", "view": 0, "site": "socket-A"})", 3).site, "socket-A");
}

TEST(WebApiRequests, AnAssemblyNeedsAPartAndAGoal) {
  const auto error_of = [](const std::string& body) {
    try {
      parse_assemble(body, 3);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error_of(R"({"view": 0, "site": "A"})").find("part is required"), std::string::npos);
  EXPECT_NE(error_of(R"({"part": "IC", "view": 0})").find("a site, or goal_x_px and goal_y_px"), std::string::npos);
  EXPECT_NE(error_of(R"({"part": "IC", "view": 0, "goal_x_px": 1})").find("goal_y_px"), std::string::npos);
  EXPECT_NE(error_of(R"({"part": "IC", "view": 5, "site": "A"})").find("no view 5"), std::string::npos);
  EXPECT_NE(error_of(R"({"part": "IC", "view": 0, "site": "A", "goal_view": 1.5})").find("assemble goal: no view"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"part": "IC", "view": 0, "site": 3})").find("site: not a string"), std::string::npos);
  EXPECT_NE(error_of(R"({"part": "IC", "view": 0, "goal_x_px": 1, "goal_y_px": 2, "angle_deg": "big"})")
                .find("angle_deg: not a number"),
            std::string::npos);
}

TEST(WebApiRequests, AGamepadSampleIsReadWithItsTypesChecked) {
  const MasterRequest m = parse_master(
      R"({"seq": 1700000000000001, "vx": 0.5, "vy": -1, "dead_man": true, "take_over": true, "device": "arm",
          "scale_um_s": 200, "source": "pad"})");
  EXPECT_EQ(m.seq, 1700000000000001u);
  EXPECT_EQ(m.vx, 0.5);
  EXPECT_EQ(m.vy, -1);
  EXPECT_EQ(m.vz, 0);
  EXPECT_TRUE(m.dead_man);
  EXPECT_TRUE(m.take_over);
  EXPECT_FALSE(m.hand_back);
  EXPECT_TRUE(m.resume);
  EXPECT_EQ(m.device, "arm");
  EXPECT_EQ(m.scale_um_s, 200);
  EXPECT_EQ(parse_master(R"({"seq": 1, "scale_um_s": 100})").device, "stage");
  const auto error_of = [](const std::string& body) {
    try {
      parse_master(body);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error_of(R"({"scale_um_s": 100})").find("seq, a whole non-negative number, is required"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"seq": -3, "scale_um_s": 100})").find("seq"), std::string::npos);
  EXPECT_NE(error_of(R"({"seq": 1.5, "scale_um_s": 100})").find("seq"), std::string::npos);
  EXPECT_NE(error_of(R"({"seq": 1})").find("scale_um_s is required"), std::string::npos);
  EXPECT_NE(error_of(R"({"seq": 1, "scale_um_s": "fast"})").find("scale_um_s: not a number"), std::string::npos);
  EXPECT_NE(error_of(R"({"seq": 1, "scale_um_s": 1, "dead_man": 1})").find("dead_man: not true or false"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"seq": 1, "scale_um_s": 1, "device": 2})").find("device: not a string"), std::string::npos);
}

TEST(WebApiRequests, BadBodiesAreInputErrorsNamingTheField) {
  EXPECT_THROW(parse_jog("[1, 2]"), InputError);
  EXPECT_THROW(parse_jog("{"), InputError);
  EXPECT_THROW(parse_jog(R"({"dx_um": "ten"})"), InputError);
  EXPECT_THROW(parse_move_to(R"({"x_um": 1})"), InputError);
  EXPECT_THROW(parse_levels(R"({"black": 1})"), InputError);
  EXPECT_THROW(parse_center(R"({"view": 0})", 3), InputError);
  EXPECT_THROW(parse_center(R"({"part": "IC", "view": 3})", 3), InputError);
  EXPECT_THROW(parse_center(R"({"part": "IC", "view": -1})", 3), InputError);
  EXPECT_THROW(parse_focus_part("{}"), InputError);
  EXPECT_THROW(parse_focus_part(R"({"part": 240})"), InputError);
  EXPECT_THROW(parse_focus_part("IC"), InputError);
}

TEST(WebApiRequests, QueryAndPathNumbersAreWholeAndBounded) {
  EXPECT_EQ(query_number({{"after", "17"}}, "after", 0), 17u);
  EXPECT_EQ(query_number({}, "after", 5), 5u);
  EXPECT_THROW(query_number({{"after", "-1"}}, "after", 0), InputError);
  EXPECT_THROW(query_number({{"after", "1x"}}, "after", 0), InputError);
  EXPECT_THROW(query_number({{"after", "99999999999999999999999"}}, "after", 0), InputError);
  EXPECT_EQ(view_index("2"), 2);
  EXPECT_THROW(view_index("1001"), InputError);
  EXPECT_THROW(view_index(""), InputError);
}

TEST(WebApiRequests, AFramesQueryHasAnAgeLimitOnlyWhenAsked) {
  const FramesQuery plain = parse_frames_query({{"after", "17"}});
  EXPECT_EQ(plain.after, 17u);
  EXPECT_FALSE(plain.max_age_ms);
  const FramesQuery fresh = parse_frames_query({{"after", "3"}, {"max_age_ms", "10"}});
  EXPECT_EQ(fresh.max_age_ms, 10u);
  EXPECT_EQ(parse_frames_query({{"max_age_ms", "60000"}}).max_age_ms, 60000u);
  try {
    parse_frames_query({{"max_age_ms", "60001"}});
    ADD_FAILURE() << "an age limit above a minute was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("max_age_ms"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_frames_query({{"max_age_ms", "-1"}}), InputError);
  EXPECT_THROW(parse_frames_query({{"after", "x"}}), InputError);
}

// Found by fuzz_web_api: a body whose "part" (or "reason") is not a string
// escaped as nlohmann::json's type_error, an internal error (500).
TEST(WebApiRequests, FuzzFoundAPartThatIsNotAStringIsAnInputError) {
  EXPECT_THROW(parse_center(R"({"part": 240})", 3), InputError);
  EXPECT_THROW(parse_stop_reason(R"({"reason": [1]})"), InputError);
}

// Seen beside that finding: a view too large for an int was converted first
// (undefined behaviour), a fractional one silently truncated.
TEST(WebApiRequests, AViewOutsideTheIntegersIsAnInputError) {
  EXPECT_THROW(parse_center(R"({"part": "IC", "view": 1e300})", 3), InputError);
  EXPECT_THROW(parse_center(R"({"part": "IC", "view": -1e300})", 3), InputError);
  EXPECT_THROW(parse_center(R"({"part": "IC", "view": 1.5})", 3), InputError);
}

}  // namespace multiscope::web
