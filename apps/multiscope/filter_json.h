#pragma once
// JSON forms of the filter module's result structs, shared by the filter,
// histogram and spectrum commands.
#include <nlohmann/json.hpp>
#include <vector>

#include "multiscope/filter/histogram.h"
#include "multiscope/filter/peaks.h"

namespace multiscope::cli {

inline nlohmann::json stats_json(const filter::HistogramStats& s) {
  return {{"pixels", s.pixels}, {"mean", s.mean}, {"std", s.std}, {"min", s.min},
          {"max", s.max},       {"p1", s.p1},     {"p50", s.p50}, {"p99", s.p99}};
}

inline nlohmann::json peaks_json(const std::vector<filter::SpectralPeak>& peaks) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : peaks)
    a.push_back({{"u", p.u_bins},
                 {"v", p.v_bins},
                 {"freq_cyc_per_px", p.freq_cyc_per_px},
                 {"period_px", p.period_px},
                 {"angle_deg", p.angle_deg},
                 {"strength_db", p.strength_db}});
  return a;
}

}  // namespace multiscope::cli
