#include "multiscope/match/candidates.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "multiscope/match/placement_scan.h"

namespace multiscope::match {

namespace {
constexpr size_t kMaxCandidates = 4096;
// Candidates kept below the threshold in a scene without a strong match,
// and how far above the threshold a strong match stands.
constexpr size_t kWeakCandidates = 16;
constexpr double kStrongMargin = 0.25;
constexpr double kClearLead = 0.15;
// Above this many passing candidates the margin rule thins them.
constexpr size_t kCrowd = 64;

// r of every key of every variant, one cell of border (kInvalid) round.
class ScoreVolume {
 public:
  ScoreVolume(int n, int kx_min, int kx_max, int ky_min, int ky_max)
      : kx0_(kx_min),
        ky0_(ky_min),
        gw_(kx_max - kx_min + 3),
        gh_(ky_max - ky_min + 3),
        v_(size_t(n) * gw_ * gh_, float(kInvalid)),
        m_(v_.size(), float(kInvalid)),
        rows_(size_t(gw_) * gh_, float(kInvalid)) {}
  float& at(int i, int kx, int ky) { return v_[index(i, kx, ky)]; }
  float at(int i, int kx, int ky) const { return v_[index(i, kx, ky)]; }
  // Row ky of variant i's plane (of r, of max3) from key kx on.
  const float* row(int i, int kx, int ky) const { return &v_[index(i, kx, ky)]; }
  const float* max_row(int i, int kx, int ky) const { return &m_[index(i, kx, ky)]; }
  // The greatest r of the 3x3 keys round (kx, ky) in variant i's plane
  // (once make_max(i) has run).
  float max3(int i, int kx, int ky) const { return m_[index(i, kx, ky)]; }
  // Separable: each row's running maximum of three, then three rows'.
  void make_max(int i) {
    const size_t p = size_t(i) * gw_ * gh_;
    for (int y = 0; y < gh_; ++y) {
      const float* v = &v_[p + size_t(y) * gw_];
      float* o = &rows_[size_t(y) * gw_];
      for (int x = 1; x + 1 < gw_; ++x) o[x] = std::max(v[x - 1], std::max(v[x], v[x + 1]));
    }
    for (int y = 1; y + 1 < gh_; ++y) {
      const float *a = &rows_[size_t(y - 1) * gw_], *b = &rows_[size_t(y) * gw_], *c = &rows_[size_t(y + 1) * gw_];
      float* o = &m_[p + size_t(y) * gw_];
      for (int x = 0; x < gw_; ++x) o[x] = std::max(a[x], std::max(b[x], c[x]));
    }
  }

 private:
  size_t index(int i, int kx, int ky) const {
    return (size_t(i) * gh_ + size_t(ky - ky0_ + 1)) * gw_ + size_t(kx - kx0_ + 1);
  }
  int kx0_, ky0_, gw_, gh_;
  std::vector<float> v_, m_, rows_;
};

// The neighbours in angle (and scale) of variant i: -1 where there is none.
std::array<int, 4> neighbours(const LevelSearch& ls, int i) {
  const int nk = ls.angles(), ns = ls.scales(), k = i % nk, j = i / nk;
  std::array<int, 4> n{-1, -1, -1, -1};
  const int kp = ls.wrap_k(k - 1), kn = ls.wrap_k(k + 1);
  if (kp >= 0 && kp < nk && kp != k) n[0] = kp + nk * j;
  if (kn >= 0 && kn < nk && kn != k) n[1] = kn + nk * j;
  if (j > 0) n[2] = k + nk * (j - 1);
  if (j + 1 < ns) n[3] = k + nk * (j + 1);
  return n;
}
// flags[x] = 1 where v[x] is at least floor_r, its own plane's max3 m[x] and
// the neighbouring planes' q[.][x]: a peak. Branch-free, so it vectorises.
void peak_flags(const float* v, const float* m, const std::array<const float*, 4>& q, float floor_r, int n,
                uint8_t* flags) {
  const float *q0 = q[0], *q1 = q[1], *q2 = q[2], *q3 = q[3];
  for (int x = 0; x < n; ++x) {
    const float r = v[x];
    flags[x] = uint8_t(r >= floor_r) & uint8_t(r >= m[x]) & uint8_t(r >= q0[x]) & uint8_t(r >= q1[x]) &
               uint8_t(r >= q2[x]) & uint8_t(r >= q3[x]);
  }
}

// The candidate of the peak at (kx, ky) of variant i, with its parabolic
// sub-step offsets on every axis that has neighbours.
Candidate peak_at(const ScoreVolume& vol, const LevelSearch& ls, int i, const std::array<int, 4>& nb, int kx, int ky) {
  const int nk = ls.angles();
  const ModelLevel& ml = ls.level();
  const float r = vol.at(i, kx, ky);
  Candidate c;
  c.kx = kx, c.ky = ky, c.k = i % nk, c.j = i / nk, c.r = r;
  c.angle = ml.angles_deg[size_t(c.k)], c.scale = ml.scales[size_t(c.j)];
  c.sx = parabola_peak(vol.at(i, kx - 1, ky), r, vol.at(i, kx + 1, ky));
  c.sy = parabola_peak(vol.at(i, kx, ky - 1), r, vol.at(i, kx, ky + 1));
  if (nb[0] >= 0 && nb[1] >= 0) c.sa = parabola_peak(vol.at(nb[0], kx, ky), r, vol.at(nb[1], kx, ky));
  if (nb[2] >= 0 && nb[3] >= 0) c.ss = parabola_peak(vol.at(nb[2], kx, ky), r, vol.at(nb[3], kx, ky));
  return c;
}
}  // namespace

std::vector<Candidate> search_top(const LevelSearch& ls, const std::vector<const TemplateVariant*>& variants,
                                  const cv::Mat& img8, float floor_r) {
  const int nk = ls.angles(), n = int(variants.size());
  auto usable = [&](int i) { return ls.angle_ok(i % nk) && ls.scale_ok(i / nk); };
  // Scores indexed by centre key; keys span the level image (plus slack).
  int kx_min = 1 << 30, kx_max = -(1 << 30), ky_min = 1 << 30, ky_max = -(1 << 30);
  std::vector<std::array<int, 4>> ranges(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    auto& r = ranges[size_t(i)];
    ls.key_range(*variants[size_t(i)], r[0], r[1], r[2], r[3]);
    if (!usable(i) || r[0] > r[1] || r[2] > r[3]) continue;
    kx_min = std::min(kx_min, r[0]), kx_max = std::max(kx_max, r[1]);
    ky_min = std::min(ky_min, r[2]), ky_max = std::max(ky_max, r[3]);
  }
  std::vector<Candidate> out;
  if (kx_min > kx_max) return out;
  ScoreVolume vol(n, kx_min, kx_max, ky_min, ky_max);
  std::vector<char> x_ok(size_t(kx_max - kx_min + 1));
  for (int kx = kx_min; kx <= kx_max; ++kx) x_ok[size_t(kx - kx_min)] = ls.x_allowed(kx);
  const ScanImage scan = make_scan_image(img8);
  std::vector<float> block;
  for (int i = 0; i < n; ++i) {
    const auto& r = ranges[size_t(i)];
    if (!usable(i) || r[0] > r[1] || r[2] > r[3]) continue;
    const TemplateVariant& v = *variants[size_t(i)];
    const int fx = int(std::floor(v.center_x)), fy = int(std::floor(v.center_y));
    const int nx = r[1] - r[0] + 1;
    block.resize(size_t(nx) * (r[3] - r[2] + 1));
    scan_placements(scan, v, r[0] - fx, r[1] - fx, r[2] - fy, r[3] - fy, block.data());
    for (int ky = r[2]; ky <= r[3]; ++ky) {
      if (!ls.y_allowed(ky)) continue;
      for (int kx = r[0]; kx <= r[1]; ++kx)
        if (x_ok[size_t(kx - kx_min)]) vol.at(i, kx, ky) = block[size_t(ky - r[2]) * nx + (kx - r[0])];
    }
    vol.make_max(i);
  }
  // A peak: no neighbour in its own plane or the neighbouring angles' and
  // scales' (3x3 keys each) holds a greater r. Each row's test runs without
  // branches (it vectorises), and the rare peaks are read off its flags.
  const int nx = kx_max - kx_min + 1;
  std::vector<uint8_t> flags(size_t(nx + 7) / 8 * 8, 0);
  for (int i = 0; i < n; ++i) {
    if (!usable(i)) continue;
    const std::array<int, 4> nb = neighbours(ls, i);
    for (int ky = ky_min; ky <= ky_max; ++ky) {
      const float* v = vol.row(i, kx_min, ky);
      const float* m = vol.max_row(i, kx_min, ky);
      std::array<const float*, 4> q;
      for (size_t a = 0; a < 4; ++a) q[a] = nb[a] < 0 ? m : vol.max_row(nb[a], kx_min, ky);
      peak_flags(v, m, q, floor_r, nx, flags.data());
      for (int x8 = 0; x8 < nx; x8 += 8) {
        uint64_t word;
        std::memcpy(&word, &flags[size_t(x8)], sizeof word);
        if (word == 0) continue;
        for (int x = x8; x < std::min(nx, x8 + 8); ++x)
          if (flags[size_t(x)]) out.push_back(peak_at(vol, ls, i, nb, kx_min + x, ky));
      }
    }
  }
  return out;
}
void prune(std::vector<Candidate>& cs, double thresh, int max_results, double margin, double angle_step,
           double scale_step, bool weak_quota) {
  std::sort(cs.begin(), cs.end(), [](const Candidate& a, const Candidate& b) { return a.r > b.r; });
  const size_t nth = std::min(cs.size(), size_t(max_results));
  // Strong: the max_results-th best stands well above the threshold, or
  // passes it well clear of the next candidate (a clear winner).
  const bool strong =
      nth > 0 && (cs[nth - 1].r >= thresh + kStrongMargin ||
                  (cs[nth - 1].r >= thresh && (cs.size() == nth || cs[nth - 1].r - cs[nth].r >= kClearLead)));
  const size_t weak = strong || !weak_quota ? 0 : std::max<size_t>(kWeakCandidates, size_t(max_results));
  std::vector<Candidate> kept;
  size_t passing = 0, below = 0;
  for (const Candidate& c : cs) {
    if (c.r <= kInvalid) break;
    const bool passes = c.r >= thresh;
    if (!passes && below >= weak) break;
    bool dup = false;
    for (const Candidate& k : kept)
      if (std::abs(k.kx - c.kx) <= 1 && std::abs(k.ky - c.ky) <= 1 &&
          std::abs(wrap_deg(k.angle - c.angle)) <= 1.5 * angle_step + 1e-9 &&
          std::abs(std::log(k.scale / c.scale)) <= 1.5 * scale_step + 1e-9) {
        dup = true;
        break;
      }
    if (dup) continue;
    kept.push_back(c);
    (passes ? passing : below) += 1;
    if (kept.size() >= kMaxCandidates) break;
  }
  if (passing > kCrowd && passing > size_t(max_results)) {
    const double floor_r = kept[size_t(max_results) - 1].r - margin;
    while (kept.size() > kCrowd && kept.back().r < floor_r) kept.pop_back();
  }
  cs.swap(kept);
}

}  // namespace multiscope::match
