#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "multiscope/filter/pipeline.h"
#include "multiscope/image/synthetic.h"

namespace multiscope::filter {
namespace {

int differing(const cv::Mat& a, const cv::Mat& b) { return cv::countNonZero(a != b); }

cv::Mat run(const char* text, const cv::Mat& img) {
  Pipeline p = Pipeline::parse(text);
  return p.apply(img);
}

TEST(Binarize, FixedOtsuAdaptive) {
  const cv::Mat tex = image::random_texture({100, 80}, 6, 2.0);
  cv::Mat want;
  cv::threshold(tex, want, 100, 255, cv::THRESH_BINARY);
  EXPECT_EQ(differing(run("binarize:t=100", tex), want), 0);
  EXPECT_EQ(differing(run("binarize:fixed,t=100", tex), want), 0);
  cv::threshold(tex, want, 100, 255, cv::THRESH_BINARY_INV);
  EXPECT_EQ(differing(run("binarize:t=100,invert", tex), want), 0);
  cv::threshold(tex, want, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  EXPECT_EQ(differing(run("binarize", tex), want), 0);
  cv::adaptiveThreshold(tex, want, 255, cv::ADAPTIVE_THRESH_GAUSSIAN_C, cv::THRESH_BINARY, 15, 3);
  EXPECT_EQ(differing(run("binarize:adaptive,size=15,c=3,weights=gaussian", tex), want), 0);
  // Otsu splits a two-level image between its levels.
  cv::Mat two(10, 10, CV_8U, cv::Scalar(60));
  two(cv::Rect(0, 0, 5, 10)).setTo(180);
  const cv::Mat b = run("binarize:otsu", two);
  EXPECT_EQ(b.at<uchar>(0, 0), 255);
  EXPECT_EQ(b.at<uchar>(0, 9), 0);
}

TEST(Convolve, KindsAreOpenCVs) {
  const cv::Mat tex = image::random_texture({100, 80}, 6, 1.0);
  cv::Mat want;
  cv::GaussianBlur(tex, want, cv::Size(), 1.5, 1.5);
  EXPECT_EQ(differing(run("convolve:gaussian,sigma=1.5", tex), want), 0);
  cv::blur(tex, want, {5, 5});
  EXPECT_EQ(differing(run("convolve:box,size=5", tex), want), 0);
  // A given kernel, divided by its sum by default.
  const cv::Mat k = (cv::Mat_<double>(3, 3) << 1, 2, 1, 2, 4, 2, 1, 2, 1) / 16.0;
  cv::filter2D(tex, want, CV_8U, k);
  EXPECT_EQ(differing(run("convolve:kernel=1,2,1;2,4,2;1,2,1", tex), want), 0);
  // A zero-sum kernel (Laplacian) is used as is, plus an offset.
  const cv::Mat lap = (cv::Mat_<double>(3, 3) << 0, 1, 0, 1, -4, 1, 0, 1, 0);
  cv::filter2D(tex, want, CV_8U, lap, cv::Point(-1, -1), 128);
  EXPECT_EQ(differing(run("convolve:kernel=0,1,0;1,-4,1;0,1,0,offset=128", tex), want), 0);
  // Sharpening raises the contrast of a blurred edge.
  cv::Mat edge(20, 20, CV_8U, cv::Scalar(50));
  edge(cv::Rect(10, 0, 10, 20)).setTo(150);
  cv::GaussianBlur(edge, edge, {}, 1.5);
  const cv::Mat s = run("convolve:sharpen,amount=1.5", edge);
  EXPECT_LT(s.at<uchar>(10, 8), edge.at<uchar>(10, 8));
  EXPECT_GT(s.at<uchar>(10, 11), edge.at<uchar>(10, 11));
}

TEST(Edges, SobelGivesTheStepHeightCannyAMap) {
  cv::Mat step(40, 40, CV_8U, cv::Scalar(40));
  step(cv::Rect(20, 0, 20, 40)).setTo(140);  // a step of 100
  for (const char* text : {"edges", "edges:sobel,aperture=5", "edges:sobel,aperture=1"}) {
    const cv::Mat e = run(text, step);
    double mx;
    cv::minMaxLoc(e, nullptr, &mx);
    EXPECT_NEAR(mx, 100, 1) << text;
    EXPECT_EQ(e.at<uchar>(20, 5), 0) << text;
  }
  const cv::Mat c = run("edges:canny,low=50,high=100", step);
  EXPECT_GT(cv::countNonZero(c), 30);
  EXPECT_EQ(cv::countNonZero(c(cv::Rect(0, 0, 15, 40))), 0);
}

}  // namespace
}  // namespace multiscope::filter
