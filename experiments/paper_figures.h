#pragma once
// The paper's own numbers, printed beside ours.
#include <array>

namespace multiscope::experiments::paper {

constexpr std::array<double, 3> kZoom = {1.0, 1.5, 3.0};
// Table 2: distance between two recognised parts, px per view.
constexpr std::array<double, 3> kTable2DistancePx = {127.764, 191.962, 383.237};
constexpr std::array<double, 3> kTable2Ratio = {1.0, 1.50247, 2.99956};
// Table 3: moving distance of a tracked part for a 1000 um stage stroke, px.
constexpr std::array<double, 3> kTable3MovingPx = {69.5, 104.4, 208.6};
// Recognition over rotation: "more than 80 % reliability for the most part".
constexpr double kRecognitionRatePct = 80.0;

}  // namespace multiscope::experiments::paper
