// notch:auto on a stream of frames: the peaks found on one frame are reused
// on the next ones (NotchOptions::refresh_frames), and a change of the
// periodic noise is noticed.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/filter/notch.h"
#include "multiscope/filter/pipeline.h"
#include "multiscope/filter/steps.h"
#include "multiscope/image/synthetic.h"
#include "test_util.h"

namespace multiscope::filter {
namespace {

using testing::Grating;

const std::vector<Grating> kFirst{{20, 7.3, 23, 0.4}, {20, 11.7, 118, 1.3}};
const std::vector<Grating> kOther{{20, 5.9, 64, 2.0}, {20, 9.8, 161, 0.7}};
const Grating kExtra{20, 15.3, 98, 1.1};

// Frame `i` of a camera: the scene changes (texture and sensor noise), the
// gratings are the camera's.
cv::Mat clean_frame(int i, cv::Size size = {640, 480}) {
  return image::random_texture(size, uint64_t(100 + i), 2.0, 50, 205);
}
cv::Mat frame(int i, const std::vector<Grating>& gs, cv::Size size = {640, 480}) {
  return testing::add_gratings(clean_frame(i, size), gs, 2.0, uint64_t(i + 1));
}

// Is some peak within 0.5 bin of the grating (or its conjugate)?
bool has_peak(const std::vector<SpectralPeak>& peaks, const Grating& g, cv::Size size) {
  for (const SpectralPeak& p : peaks)
    for (double s : {1.0, -1.0})
      if (std::hypot(p.u_bins - s * g.fx() * size.width, p.v_bins - s * g.fy() * size.height) <= 0.5) return true;
  return false;
}

double psnr_gain(const cv::Mat& out, const cv::Mat& noisy, const cv::Mat& clean) {
  return cv::PSNR(out, clean) - cv::PSNR(noisy, clean);
}

// The same frame again: the kept peaks, and the output of the first frame
// to within the float rounding of the column-subset transform.
TEST(NotchReuse, SameFrameTwiceGivesTheSameOutput) {
  const cv::Mat noisy = frame(0, kFirst);
  for (auto backend : {FftBackend::fftw, FftBackend::opencv}) {
    SCOPED_TRACE(backend_name(backend));
    NotchFilter f({}, backend);
    std::vector<SpectralPeak> p1, p2;
    const cv::Mat out1 = f.apply(noisy, &p1), out2 = f.apply(noisy, &p2);
    ASSERT_EQ(p1.size(), p2.size());
    for (size_t i = 0; i < p1.size(); ++i) {
      EXPECT_EQ(p1[i].u_bins, p2[i].u_bins);
      EXPECT_EQ(p1[i].v_bins, p2[i].v_bins);
    }
    cv::Mat diff;
    cv::absdiff(out1, out2, diff);
    double worst = 0;
    cv::minMaxLoc(diff, nullptr, &worst);
    EXPECT_LE(worst, 1.0);
    EXPECT_LE(cv::countNonZero(diff), int(0.001 * double(diff.total())));
  }
}

// New frames with the same noise: a reused filter reports the first frame's
// peaks and filters as well as a fresh filter does on each frame.
TEST(NotchReuse, ReusedFilterMatchesAFreshOneOnNewFrames) {
  NotchFilter reused;
  std::vector<SpectralPeak> first;
  for (int i = 0; i < 6; ++i) {
    SCOPED_TRACE(::testing::Message() << "frame " << i);
    const cv::Mat noisy = frame(i, kFirst), clean = clean_frame(i);
    std::vector<SpectralPeak> pr, pf;
    const cv::Mat out_r = reused.apply(noisy, &pr);
    NotchFilter fresh;
    const cv::Mat out_f = fresh.apply(noisy, &pf);
    if (i == 0) {
      first = pr;
      EXPECT_EQ(cv::norm(out_r, out_f, cv::NORM_INF), 0.0);  // a first frame is a fresh filter's
    }
    ASSERT_EQ(pr.size(), first.size());
    for (size_t k = 0; k < pr.size(); ++k) EXPECT_EQ(pr[k].u_bins, first[k].u_bins);
    for (const Grating& g : kFirst) EXPECT_TRUE(has_peak(pr, g, noisy.size()));
    EXPECT_GE(cv::PSNR(out_r, out_f), 45.0);
    EXPECT_GE(psnr_gain(out_r, noisy, clean), 15.0);
    EXPECT_GE(psnr_gain(out_r, noisy, clean), psnr_gain(out_f, noisy, clean) - 0.5);
  }
}

// refresh=1 searches every frame: the filter of one frame, exactly.
TEST(NotchReuse, RefreshOneIsAFreshFilterEveryFrame) {
  NotchOptions o;
  o.refresh_frames = 1;
  NotchFilter every(o);
  for (int i = 0; i < 3; ++i) {
    const cv::Mat noisy = frame(i, i == 2 ? kOther : kFirst);
    NotchFilter fresh;
    EXPECT_EQ(cv::norm(every.apply(noisy), fresh.apply(noisy), cv::NORM_INF), 0.0) << "frame " << i;
  }
}

// The gratings change: the kept peaks lose their power, and that very frame
// is searched afresh.
TEST(NotchReuse, ReplacedGratingsAreFoundOnTheFrameTheyChange) {
  NotchFilter f;
  std::vector<SpectralPeak> peaks;
  f.apply(frame(0, kFirst), &peaks);
  f.apply(frame(1, kFirst), &peaks);
  const cv::Mat noisy = frame(2, kOther);
  const cv::Mat out = f.apply(noisy, &peaks);
  for (const Grating& g : kOther) EXPECT_TRUE(has_peak(peaks, g, noisy.size()));
  for (const Grating& g : kFirst) EXPECT_FALSE(has_peak(peaks, g, noisy.size()));
  EXPECT_GE(psnr_gain(out, noisy, clean_frame(2)), 15.0);
  // Half the gratings gone is a change too.
  const cv::Mat half = frame(3, {kOther[0]});
  f.apply(half, &peaks);
  EXPECT_FALSE(has_peak(peaks, kOther[1], half.size()));
}

// A grating that appears while the kept ones stay (or on a camera that had
// none) is found by the next full search, refresh_frames frames after the
// last one; meanwhile the kept ones are still removed.
TEST(NotchReuse, AppearingGratingIsFoundWithinRefreshFrames) {
  for (bool clean_at_first : {false, true}) {
    SCOPED_TRACE(clean_at_first ? "clean at first" : "one grating at first");
    NotchOptions o;
    o.refresh_frames = 4;
    NotchFilter f(o);
    const std::vector<Grating> before = clean_at_first ? std::vector<Grating>{} : std::vector<Grating>{kFirst[0]};
    std::vector<Grating> after = before;
    after.push_back(kExtra);
    std::vector<SpectralPeak> peaks;
    f.apply(frame(0, before), &peaks);
    EXPECT_EQ(peaks.empty(), clean_at_first);
    int found_at = -1;
    for (int i = 1; i <= 8 && found_at < 0; ++i) {
      const cv::Mat noisy = frame(i, after);
      const cv::Mat out = f.apply(noisy, &peaks);
      if (has_peak(peaks, kExtra, noisy.size())) {
        found_at = i;
        EXPECT_GE(psnr_gain(out, noisy, clean_frame(i)), 15.0);
      } else if (!clean_at_first) {
        // The kept grating is still removed.
        const cv::Mat n_after = testing::to_float(out) - testing::to_float(clean_frame(i));
        EXPECT_LE(std::abs(testing::amplitude_at(n_after, kFirst[0].fx(), kFirst[0].fy())), 0.2 * 20);
      }
    }
    // Frames 1-3 reuse frame 0's peaks; frame 4 searches.
    EXPECT_EQ(found_at, 4);
  }
}

// A new image size starts afresh.
TEST(NotchReuse, NewImageSizeIsSearched) {
  NotchFilter f;
  std::vector<SpectralPeak> peaks;
  f.apply(frame(0, kFirst), &peaks);
  const cv::Mat small = frame(1, kOther, {320, 240});
  const cv::Mat out = f.apply(small, &peaks);
  for (const Grating& g : kOther) EXPECT_TRUE(has_peak(peaks, g, small.size()));
  EXPECT_GE(psnr_gain(out, small, clean_frame(1, {320, 240})), 15.0);
}

TEST(NotchReuse, RefreshArgument) {
  EXPECT_EQ(parse_notch_args("auto,refresh=5").refresh_frames, 5);
  EXPECT_EQ(parse_notch_args("auto").refresh_frames, NotchOptions{}.refresh_frames);
  for (const char* bad : {"notch:auto,refresh=0", "notch:auto,refresh=2.5", "notch:at=3,4,refresh=2"}) {
    try {
      Pipeline::parse(bad);
      ADD_FAILURE() << bad << " parsed";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("refresh"), std::string::npos) << e.what();
    }
  }
  NotchOptions o;
  o.refresh_frames = 0;
  EXPECT_THROW(NotchFilter{o}, InputError);
}

TEST(NotchReuse, SpreadArgument) {
  EXPECT_EQ(parse_notch_args("auto,spread=0").min_spread, 0.0);
  EXPECT_EQ(parse_notch_args("auto,spread=0.8").min_spread, 0.8);
  EXPECT_EQ(parse_notch_args("auto").min_spread, NotchOptions{}.min_spread);
  for (const char* bad : {"notch:auto,spread=-0.1", "notch:auto,spread=1.5", "notch:at=3,4,spread=0.5"}) {
    try {
      Pipeline::parse(bad);
      ADD_FAILURE() << bad << " parsed";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("spread"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace multiscope::filter
