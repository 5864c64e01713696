#include "multiscope/filter/pipeline.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::filter {
namespace {

// The message of the InputError that parsing `text` throws.
std::string parse_error(const std::string& text) {
  try {
    Pipeline::parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Pipeline, ParsesTheIssueExampleAndTheDefault) {
  Pipeline p = Pipeline::parse(" levels:black=30, white=150 | notch:auto |open:3 ");
  ASSERT_EQ(p.steps().size(), 3u);
  EXPECT_EQ(p.steps()[0].name, "levels");
  EXPECT_EQ(p.steps()[1].text, "notch:auto");
  EXPECT_EQ(p.text(), "levels:black=30, white=150|notch:auto|open:3");
  Pipeline d = Pipeline::parse(kDefaultPipeline);
  EXPECT_EQ(d.steps().size(), 3u);
  Pipeline bare = Pipeline::parse("levels|notch|open");
  EXPECT_EQ(bare.steps().size(), 3u);
  for (const std::string& name : step_names()) EXPECT_NO_THROW(Pipeline::parse(name)) << name;
}

TEST(Pipeline, EmptyTextIsTheIdentityAndReportsSteps) {
  const cv::Mat tex = image::random_texture({64, 48}, 1);
  Pipeline none = Pipeline::parse("  ");
  EXPECT_EQ(cv::countNonZero(none.apply(tex) != tex), 0);
  Pipeline p = Pipeline::parse("levels:black=10,white=200|rank:median");
  std::vector<StepReport> r;
  p.apply(tex, &r);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].step, "levels:black=10,white=200");
  EXPECT_GE(r[1].ms, 0.0);
  // Colour and 16-bit inputs go through the library's grey conversion.
  cv::Mat bgr;
  cv::cvtColor(tex, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(cv::countNonZero(none.apply(bgr) != tex), 0);
}

// Errors name the step, its position and the argument.
TEST(Pipeline, ErrorsNameTheStepAndTheArgument) {
  const struct {
    const char* text;
    std::vector<std::string> names;
  } cases[] = {
      {"levels|frobnicate", {"step 2", "unknown step 'frobnicate'", "levels, equalize"}},
      {"open:3||close", {"step 2", "empty"}},
      {"open:", {"open (step 1)", "nothing after ':'"}},
      {"open:4", {"open (step 1)", "size", "odd"}},
      {"open:abc", {"open (step 1)", "size", "'abc'"}},
      {"open:sise=3", {"open (step 1)", "sise", "unknown argument", "size, shape"}},
      {"open:shape=star", {"open (step 1)", "shape", "rect, cross, ellipse", "'star'"}},
      {"levels:black=30,white=20", {"levels (step 1)", "white", "greater than black"}},
      {"levels:black=abc", {"levels (step 1)", "black", "expected a number", "'abc'"}},
      {"levels:black=300", {"levels (step 1)", "black", "[0, 254]"}},
      {"levels:auto,black=3", {"levels (step 1)", "black", "not several"}},
      {"levels:low=99,high=1", {"levels (step 1)", "high", "greater than low"}},
      {"levels:black=3,black=4", {"levels (step 1)", "black", "twice"}},
      {"equalize:fast", {"equalize (step 1)", "'fast'"}},
      {"open:3|notch:threshold=x", {"notch (step 2)", "threshold", "'x'"}},
      {"notch:at=1,2;3", {"notch (step 1)", "at", "u,v pairs"}},
      {"notch:at=1,2,threshold=9", {"notch (step 1)", "threshold", "only for auto"}},
      {"notch:mask=/no/such/mask.png", {"notch (step 1)", "mask", "/no/such/mask.png", "no such file"}},
      {"notch:auto,width=0", {"notch (step 1)", "width"}},
      {"rank:median,p=20", {"rank (step 1)", "p", "not both"}},
      {"rank:p=120", {"rank (step 1)", "p", "[0, 100]"}},
      {"binarize:otsu,t=3", {"binarize (step 1)", "t", "only for fixed"}},
      {"binarize:sometimes", {"binarize (step 1)", "'sometimes'"}},
      {"convolve:box,sigma=2", {"convolve (step 1)", "sigma", "box"}},
      {"convolve:kernel=1,2;3", {"convolve (step 1)", "kernel", "different lengths"}},
      {"convolve:kernel=1,1", {"convolve (step 1)", "kernel", "odd"}},
      {"edges:sobel,low=3", {"edges (step 1)", "low", "only for canny"}},
      {"edges:canny,aperture=4", {"edges (step 1)", "aperture"}},
      {"thin:fast", {"thin (step 1)", "'fast'", "zhang, guo"}},
      {"thicken:-1", {"thicken (step 1)", "passes"}},
  };
  for (const auto& c : cases) {
    const std::string msg = parse_error(c.text);
    for (const std::string& n : c.names) EXPECT_NE(msg.find(n), std::string::npos) << c.text << " -> " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(Pipeline, MovesButDoesNotCopy) {
  static_assert(!std::is_copy_constructible_v<Pipeline>);
  static_assert(std::is_move_constructible_v<Pipeline>);
  Pipeline a = Pipeline::parse("notch:auto");
  Pipeline b = std::move(a);
  const cv::Mat tex = image::random_texture({64, 48}, 2);
  EXPECT_EQ(b.apply(tex).size(), tex.size());
}

}  // namespace
}  // namespace multiscope::filter
