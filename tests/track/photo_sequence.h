#pragma once
// Footage made from real photographs (unpacked from Debian packages by
// scripts/fetch-test-data.sh; nothing of them is committed): a textured part
// cut from one photograph moves over another, 640x480, 150 frames, turning
// by up to 60 degrees, under gain flicker (+-15 %, offset +-10), sensor noise
// (sigma 4 grey levels) and a burst of defocus (frames 80-95, blur up to
// sigma 2.5 px). The truth is the model's centre and turn: the model is the
// box `init_box` cut from frame 0, where the part lies unturned with the box's
// centre on its own. Used by the tracking tests, the `track` CLI test and
// the benchmark.
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/testdata.h"

namespace multiscope::testing {

struct PhotoSequence {
  std::string name;
  std::vector<cv::Mat> frames;
  std::vector<cv::Point3d> truth;  // per frame: model centre x, y (px) and turn (deg, ccw)
  cv::Rect init_box;               // the model in frame 0
};

struct PhotoSequenceSpec {
  const char *part_dir, *part_file;
  cv::Rect part_region;  // cut from the part's photograph, halved (band-limited) to 128x96
  const char *ground_dir, *ground_file;
  double turn_deg;   // the largest turn
  double turn_back;  // share of it turned back by the end (0: ends at the largest)
  uint64_t seed;
};

inline const char* kSkimageData = "usr/lib/python3/dist-packages/skimage/data";
inline const char* kOpencvData = "usr/share/doc/opencv-doc/examples/data";

inline std::vector<PhotoSequenceSpec> photo_sequence_specs() {
  return {{kSkimageData, "ihc.png", {128, 160, 256, 192}, kSkimageData, "gravel.png", 60, 0, 11},
          {kSkimageData, "astronaut.png", {150, 30, 256, 192}, kSkimageData, "grass.png", -60, 0, 12},
          {kOpencvData, "baboon.jpg", {128, 160, 256, 192}, kSkimageData, "brick.png", 60, 0.6, 13}};
}

// Sequence `which` (0, 1, 2) of `frames` frames, or nothing when its photographs are absent.
inline std::optional<PhotoSequence> photo_sequence(int which, int frames = 150) {
  const PhotoSequenceSpec s = photo_sequence_specs().at(size_t(which));
  const cv::Mat part_photo = read_testdata_or_empty(s.part_dir, s.part_file);
  const cv::Mat ground_photo = read_testdata_or_empty(s.ground_dir, s.ground_file);
  if (part_photo.empty() || ground_photo.empty()) return std::nullopt;
  PhotoSequence q;
  q.name = std::string(s.part_file) + " on " + s.ground_file;
  cv::Mat part, ground, partf, groundf;
  cv::resize(part_photo(s.part_region), part, {128, 96}, 0, 0, cv::INTER_AREA);
  cv::resize(ground_photo, ground, {640, 480}, 0, 0, cv::INTER_LINEAR);
  part.convertTo(partf, CV_32F);
  ground.convertTo(groundf, CV_32F);
  const cv::Mat ones(part.size(), CV_32F, cv::Scalar(1));
  const cv::Point2d pc((part.cols - 1) / 2.0, (part.rows - 1) / 2.0);
  // The box is the part less a 4 px margin (its edges blend with the ground), centred on it.
  q.init_box = cv::Rect(260, 196, 120, 88);
  const cv::Point2d c0(q.init_box.x + (q.init_box.width - 1) / 2.0, q.init_box.y + (q.init_box.height - 1) / 2.0);
  cv::RNG rng(s.seed);
  constexpr double kPi = 3.14159265358979323846;
  for (int i = 0; i < frames; ++i) {
    const double u = double(i) / double(std::max(frames - 1, 1));
    // Turn: up to the largest by 70 % of the way, then back by turn_back of it.
    const double up = std::min(u / 0.7, 1.0), back = std::max(0.0, (u - 0.7) / 0.3);
    const double turn =
        s.turn_deg * (0.5 - 0.5 * std::cos(kPi * up)) * (1 - s.turn_back * (0.5 - 0.5 * std::cos(kPi * back)));
    const cv::Point2d c(c0.x + 150 * std::sin(2 * kPi * 0.8 * u) + 20 * std::sin(2 * kPi * 3 * u),
                        c0.y + 90 * std::sin(2 * kPi * 1.3 * u));
    q.truth.emplace_back(c.x, c.y, turn);
    // Part pixel p lands at c + R (p - pc), R turning counter-clockwise on screen.
    const double a = turn * kPi / 180, cs = std::cos(a), sn = std::sin(a);
    const cv::Matx23d m(cs, sn, c.x - cs * pc.x - sn * pc.y, -sn, cs, c.y + sn * pc.x - cs * pc.y);
    cv::Mat warped, cover;
    cv::warpAffine(partf, warped, m, ground.size(), cv::INTER_CUBIC, cv::BORDER_CONSTANT);
    cv::warpAffine(ones, cover, m, ground.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::Mat f = groundf.mul(1 - cover) + warped.mul(cover);
    if (i >= 80 && i <= 95) {  // the defocus burst: blur up and down again
      const double sigma = 2.5 * (1 - std::abs(i - 87.5) / 8.0);
      if (sigma > 0.05) cv::GaussianBlur(f, f, {0, 0}, sigma);
    }
    const double gain = 1 + 0.15 * rng.uniform(-1.0, 1.0), offset = 10 * rng.uniform(-1.0, 1.0);
    cv::Mat noise(f.size(), CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0, 4);
    f = f * gain + offset + noise;
    cv::Mat out;
    f.convertTo(out, CV_8U);  // rounds and saturates
    q.frames.push_back(out);
  }
  return q;
}

}  // namespace multiscope::testing
