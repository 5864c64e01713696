#pragma once
// What the benchmarks time with: the median of a run's samples (0 for none),
// milliseconds since a moment, and a search's candidate counts as counters.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "multiscope/match/ncc_search.h"

namespace multiscope::bench {

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

inline double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The last search's candidates: at the top level and scored at full resolution.
inline void stats_counters(benchmark::State& st, const match::SearchStats& s) {
  st.counters["top"] = s.top_level;
  st.counters["cand_top"] = s.candidates.empty() ? 0 : s.candidates.back();
  st.counters["cand_l0"] = s.candidates.empty() ? 0 : s.candidates.front();
}

}  // namespace multiscope::bench
