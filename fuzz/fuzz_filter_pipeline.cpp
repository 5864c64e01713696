// The pipeline text (filter/pipeline.h): parsed, and when it parses, run on
// a small image so each step's arguments meet real pixels.
#include <opencv2/core.hpp>

#include "fuzz_input.h"
#include "multiscope/filter/pipeline.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 512) return 0;  // a pipeline is a line of text
  const std::string text = multiscope::fuzz::text_of(data, size);
  multiscope::fuzz::expect_only_input_errors([&] {
    multiscope::filter::Pipeline p =
        multiscope::filter::Pipeline::parse(text, multiscope::filter::FftPlanning::estimate);
    cv::Mat image(48, 64, CV_8UC1);
    cv::randu(image, 0, 256);
    p.apply(image);
  });
  return 0;
}
