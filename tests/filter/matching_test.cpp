// Recognition after filtering: the matcher on views of three contrasts with
// periodic and sensor noise, before and after the default pipeline.
#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/imgproc.hpp>

#include "multiscope/filter/pipeline.h"
#include "multiscope/image/synthetic.h"
#include "multiscope/match/ncc_search.h"
#include "test_util.h"

namespace multiscope::filter {
namespace {

TEST(MatchingAfterFiltering, DefaultPipelineRaisesTheRecognitionRate) {
  const cv::Mat tex = image::random_texture({900, 900}, 42, 2.5);
  const cv::Mat model_img = tex(cv::Rect(386, 386, 128, 128)).clone();  // centre (449.5, 449.5) in tex
  match::ModelOptions mo;
  mo.angles = {-180, 180};
  const match::NccModel model = match::NccModel::create(model_img, {}, mo);
  match::SearchOptions so;
  so.angles = {-180, 180};
  cv::RNG rng(2024);
  const int trials = 27;  // every contrast with every noise amplitude, three times
  int found_before = 0, found_after = 0;
  for (int t = 0; t < trials; ++t) {
    const double x = rng.uniform(110.0, 530.0), y = rng.uniform(110.0, 370.0), angle = rng.uniform(-180.0, 180.0);
    cv::Mat view = image::place(tex, {640, 480}, 449.5, 449.5, x, y, angle);
    // The three cameras' contrasts (the high-zoom one dimmest).
    const double contrast[3] = {0.8, 0.5, 0.3};
    view.convertTo(view, CV_8U, contrast[t % 3], 128 * (1 - contrast[t % 3]) - 20);
    const double amplitude[3] = {10, 15, 20};  // grey levels, each of two gratings
    const double a = amplitude[(t / 3) % 3];
    const std::vector<testing::Grating> gs{{a, rng.uniform(4.5, 14.0), rng.uniform(0.0, 180.0), rng.uniform(0.0, 6.0)},
                                           {a, rng.uniform(4.5, 14.0), rng.uniform(0.0, 180.0), rng.uniform(0.0, 6.0)}};
    cv::Mat noisy = testing::add_gratings(view, gs, 3.0, uint64_t(t) + 1);
    for (int i = 0; i < 600; ++i) noisy.at<uchar>(rng.uniform(0, 480), rng.uniform(0, 640)) = 255;  // hot pixels
    auto recognised = [&](const cv::Mat& img) {
      const auto m = match::find_matches(model, img, so);
      return !m.empty() && std::hypot(m[0].x - x, m[0].y - y) <= 2.0 &&
             std::abs(std::remainder(m[0].angle_deg - angle, 360.0)) <= 2.0;
    };
    found_before += recognised(noisy);
    // Every pose has gratings of its own, as if from another camera: a fresh
    // pipeline each (a camera's pipeline reuses its peaks between frames,
    // which is right for a camera's fixed-pattern noise, not here).
    Pipeline pipeline = Pipeline::parse(kDefaultPipeline);
    found_after += recognised(pipeline.apply(noisy));
  }
  const double before = 100.0 * found_before / trials, after = 100.0 * found_after / trials;
  std::cout << "[ figures  ] recognition with periodic + sensor noise: " << before << " % before, " << after
            << " % after '" << kDefaultPipeline << "' (" << trials << " poses)\n";
  RecordProperty("recognition_before_percent", std::to_string(before));
  RecordProperty("recognition_after_percent", std::to_string(after));
  EXPECT_GE(after, before + 30.0);
  EXPECT_GE(after, 90.0);
}

}  // namespace
}  // namespace multiscope::filter
