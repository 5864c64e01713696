#include "multiscope/rig/calibration.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "multiscope/common/error.h"
#include "multiscope/match/ncc_search.h"

namespace multiscope::rig {

namespace {
// A patch must match at least this well to count as found.
constexpr double kMinScore = 60.0;
// The search window around the nominal prediction, px.
constexpr int kSearchWindowPx = 24;

cv::Matx22d linear(const cv::Matx23d& m) { return {m(0, 0), m(0, 1), m(1, 0), m(1, 1)}; }

// Divides every frame of each view by the view's flat field: the mean over
// the sequence, blurred far beyond the texture's scale, keeps only the smooth
// gain that vignetting puts on the sensor. Left in, that gain moves as the
// patch crosses the field and biases the matches by a turn-like pattern.
void divide_flat_field(std::vector<std::vector<cv::Mat>>& shots) {
  const size_t nv = shots[0].size();
  for (size_t v = 0; v < nv; ++v) {
    cv::Mat sum;
    for (auto& s : shots) {
      cv::Mat f;
      s[v].convertTo(f, CV_32F);
      if (sum.empty())
        sum = f;
      else
        sum += f;
    }
    sum /= double(shots.size());
    const double sigma = 0.08 * std::min(sum.cols, sum.rows);
    cv::Mat field;
    cv::GaussianBlur(sum, field, cv::Size(), sigma, sigma, cv::BORDER_REFLECT);
    const double mean = cv::mean(field)[0];
    if (!(mean > 1.0)) continue;  // a black view: nothing to correct (the texture check reports it)
    cv::max(field, 1.0, field);
    for (auto& s : shots) {
      cv::Mat f;
      s[v].convertTo(f, CV_32F);
      cv::divide(f, field, f, mean);
      f.convertTo(s[v], CV_8U);
    }
  }
}

}  // namespace

AffineFit fit_stage_affine(const std::vector<StagePoint>& points, double outlier_px) {
  if (points.size() < 3) throw InputError("calibration: fewer than 3 matched stage positions");
  std::vector<cv::Point2f> from, to;
  for (const auto& p : points) {
    from.emplace_back(float(p.stage_um.x), float(p.stage_um.y));
    to.emplace_back(float(p.px.x), float(p.px.y));
  }
  // RANSAC rejects outliers; estimateAffine2D then refines on the inliers
  // (Levenberg-Marquardt). Float inputs are OpenCV's; refit in double below.
  std::vector<uchar> inl;
  cv::Mat a = cv::estimateAffine2D(from, to, inl, cv::RANSAC, outlier_px, 4000, 0.999, 20);
  if (a.empty()) throw InputError("calibration: the stage positions are degenerate (collinear?)");
  // Exact linear least squares in double on the inliers.
  cv::Mat A, bx, by;
  int n = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!inl[i]) continue;
    const double row[3] = {points[i].stage_um.x, points[i].stage_um.y, 1.0};
    A.push_back(cv::Mat(1, 3, CV_64F, const_cast<double*>(row)).clone());
    bx.push_back(points[i].px.x);
    by.push_back(points[i].px.y);
    ++n;
  }
  if (n < 3) throw InputError("calibration: fewer than 3 consistent positions");
  cv::Mat sx, sy;
  if (!cv::solve(A, bx, sx, cv::DECOMP_SVD) || !cv::solve(A, by, sy, cv::DECOMP_SVD))
    throw InputError("calibration: the stage positions are degenerate");
  AffineFit f;
  for (int k = 0; k < 3; ++k) f.px_from_stage(0, k) = sx.at<double>(k), f.px_from_stage(1, k) = sy.at<double>(k);
  if (std::abs(cv::determinant(linear(f.px_from_stage))) < 1e-12)
    throw InputError("calibration: the stage positions are degenerate");
  double ss = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!inl[i]) continue;
    const auto& m = f.px_from_stage;
    const cv::Point2d s = points[i].stage_um;
    const double ex = m(0, 0) * s.x + m(0, 1) * s.y + m(0, 2) - points[i].px.x;
    const double ey = m(1, 0) * s.x + m(1, 1) * s.y + m(1, 2) - points[i].px.y;
    ss += ex * ex + ey * ey;
  }
  f.rms_px = std::sqrt(ss / n);
  f.rms_um = f.rms_px / std::sqrt(std::abs(cv::determinant(linear(f.px_from_stage))));
  f.inliers = n;
  f.samples = int(points.size());
  return f;
}

std::vector<geometry::ViewGeometry> views_from_fits(const std::vector<AffineFit>& fits,
                                                    const std::vector<geometry::ViewGeometry>& nominal, int reference) {
  CV_Assert(fits.size() == nominal.size() && reference >= 0 && reference < int(fits.size()));
  // p = A (P + s) + t = A s + c with c = A P + t. The reference's t is its
  // image centre by definition, which fixes the patch's plate position P.
  const auto& fr = fits[size_t(reference)].px_from_stage;
  const cv::Size rs = nominal[size_t(reference)].size_px;
  const cv::Vec2d tr((rs.width - 1) / 2.0, (rs.height - 1) / 2.0);
  const cv::Vec2d P = linear(fr).inv() * (cv::Vec2d(fr(0, 2), fr(1, 2)) - tr);
  std::vector<geometry::ViewGeometry> out;
  for (size_t v = 0; v < fits.size(); ++v) {
    const auto& f = fits[v].px_from_stage;
    const cv::Vec2d t = cv::Vec2d(f(0, 2), f(1, 2)) - linear(f) * P;
    geometry::ViewGeometry g = nominal[v];
    g.px_from_um = cv::Matx23d(f(0, 0), f(0, 1), t[0], f(1, 0), f(1, 1), t[1]);
    out.push_back(g);
  }
  return out;
}

CalibrationPlan default_plan(const RigConfig& rig, int grid, int frames_per_position) {
  if (grid < 3 || grid % 2 == 0) throw InputError("calibration: the grid must be odd and at least 3");
  CalibrationPlan plan;
  plan.grid = grid;
  plan.frames_per_position = frames_per_position;
  const geometry::ViewGeometry& ref = rig.cameras.at(size_t(rig.reference_camera())).geometry;
  const double upp = ref.um_per_px();
  const double margin_px = plan.patch_px / 2.0 + kSearchWindowPx + 8;
  const double hx = std::max(0.0, (ref.size_px.width / 2.0 - margin_px) * upp);
  const double hy = std::max(0.0, (ref.size_px.height / 2.0 - margin_px) * upp);
  plan.stage_um.push_back({0, 0});
  const int k = plan.grid / 2;
  for (int j = -k; j <= k; ++j)
    for (int i = -k; i <= k; ++i)
      if (i || j) plan.stage_um.push_back({hx * i / k, hy * j / k});
  return plan;
}

std::vector<ViewCalibration> calibrate_views(const RigConfig& rig, const CaptureFn& capture,
                                             const CalibrationPlan& plan) {
  if (plan.stage_um.size() < 9) throw InputError("calibration: the plan needs at least 9 stage positions");
  const size_t nv = rig.cameras.size();
  std::vector<std::vector<cv::Mat>> shots;
  if (plan.frames_per_position < 1) throw InputError("calibration: frames per position must be at least 1");
  for (const cv::Point2d s : plan.stage_um) {
    // The mean of a few exposures at rest: sensor noise is what limits the
    // precision in the smooth high-zoom views.
    std::vector<cv::Mat> sum;
    for (int k = 0; k < plan.frames_per_position; ++k) {
      const std::vector<cv::Mat> f = capture(s);
      if (f.size() != nv) throw InputError("calibration: the capture returned the wrong number of views");
      if (sum.empty()) sum.resize(nv);
      for (size_t v = 0; v < nv; ++v) {
        if (f[v].type() != CV_8UC1) throw InputError("calibration: views must be 8-bit grey");
        cv::Mat fv;
        f[v].convertTo(fv, CV_32F);
        if (sum[v].empty())
          sum[v] = fv;
        else
          sum[v] += fv;
      }
    }
    std::vector<cv::Mat> mean(nv);
    for (size_t v = 0; v < nv; ++v) sum[v].convertTo(mean[v], CV_8U, 1.0 / plan.frames_per_position);
    shots.push_back(std::move(mean));
  }
  if (plan.flat_field) divide_flat_field(shots);
  const std::vector<cv::Mat>& first = shots[0];
  const int half = plan.patch_px / 2;
  for (size_t v = 0; v < nv; ++v)
    if (first[v].cols < 3 * plan.patch_px || first[v].rows < 3 * plan.patch_px)
      throw InputError("calibration: view " + rig.cameras[v].name + " is too small for the patch");
  // The reference view's most textured patch near its centre marks one plate
  // point; every view must track that same point, or the views' offsets could
  // not be compared.
  const size_t ref = size_t(rig.reference_camera());
  const cv::Mat& rimg = first[ref];
  cv::Rect rbox;
  double best_sd = -1;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const cv::Rect r(rimg.cols / 2 - half + dx * half / 2, rimg.rows / 2 - half + dy * half / 2, plan.patch_px,
                       plan.patch_px);
      cv::Scalar mean, sd;
      cv::meanStdDev(rimg(r), mean, sd);
      if (sd[0] > best_sd) best_sd = sd[0], rbox = r;
    }
  if (best_sd < 2.0)
    throw InputError("calibration: view " + rig.cameras[ref].name + " shows no texture to match near its centre");
  const cv::Point2d rcentre(rbox.x + (rbox.width - 1) / 2.0, rbox.y + (rbox.height - 1) / 2.0);
  const geometry::ViewGeometry& rg = rig.cameras[ref].geometry;

  std::vector<match::NccModel> models;
  std::vector<cv::Point2d> origin_px;  // where the plate point is in each view at the first position
  std::vector<cv::Point2d> offset_px;  // tracked patch centre minus the plate point
  for (size_t v = 0; v < nv; ++v) {
    const cv::Mat& img = first[v];
    cv::Point2d q = rcentre;
    if (v != ref) {
      // Find the plate point: the reference patch brought to this view's
      // nominal scale, searched near the nominal prediction, allowing the
      // small rotation between cameras.
      const geometry::ViewGeometry& g = rig.cameras[v].geometry;
      const double k = rg.um_per_px() / g.um_per_px();
      cv::Mat small;
      cv::resize(rimg(rbox), small, cv::Size(), k, k, k < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
      // resize keeps pixel-area centres: the patch centre maps to the small
      // image's centre ((w-1)/2) up to the rounding of its size.
      const double scx = (rbox.width * k) / 2.0 - 0.5, scy = (rbox.height * k) / 2.0 - 0.5;
      const double mcx = (small.cols - 1) / 2.0, mcy = (small.rows - 1) / 2.0;
      match::ModelOptions mo;
      mo.angles = {-2, 2};
      const auto pm = match::NccModel::create(small, {}, mo);
      match::SearchOptions so;
      so.angles = {-2, 2};
      so.min_score = kMinScore;
      const cv::Point2d pred = g.to_px(rg.to_um(rcentre));
      so.region = cv::Rect(int(pred.x) - 3 * kSearchWindowPx, int(pred.y) - 3 * kSearchWindowPx, 6 * kSearchWindowPx,
                           6 * kSearchWindowPx) &
                  cv::Rect(0, 0, img.cols, img.rows);
      const auto found = match::find_matches(pm, img, so);
      if (found.empty())
        throw InputError("calibration: view " + rig.cameras[v].name + " does not show the reference view's patch");
      q = {found[0].x + (scx - mcx), found[0].y + (scy - mcy)};
    }
    const cv::Rect box =
        cv::Rect(int(std::lround(q.x)) - half, int(std::lround(q.y)) - half, plan.patch_px, plan.patch_px) &
        cv::Rect(0, 0, img.cols, img.rows);
    if (box.width != plan.patch_px || box.height != plan.patch_px)
      throw InputError("calibration: the patch leaves view " + rig.cameras[v].name);
    cv::Scalar mean, sd;
    cv::meanStdDev(img(box), mean, sd);
    if (sd[0] < 2.0)
      throw InputError("calibration: view " + rig.cameras[v].name + " shows no texture to match near its centre");
    models.push_back(match::NccModel::create(img(box).clone()));
    const cv::Point2d bc(box.x + (box.width - 1) / 2.0, box.y + (box.height - 1) / 2.0);
    origin_px.push_back(bc);
    offset_px.push_back(bc - q);
  }
  std::vector<ViewCalibration> out(nv);
  for (size_t k = 0; k < plan.stage_um.size(); ++k) {
    const cv::Point2d s = plan.stage_um[k];
    const std::vector<cv::Mat>& imgs = shots[k];
    for (size_t v = 0; v < nv; ++v) {
      // Predict from the nominal geometry, search a window around it.
      const geometry::ViewGeometry& g = rig.cameras[v].geometry;
      const cv::Point2d d = g.to_px(s - plan.stage_um[0]) - g.to_px({0, 0});
      const cv::Point2d p = origin_px[v] + d;
      match::SearchOptions so;
      so.min_score = kMinScore;
      so.region =
          cv::Rect(int(p.x) - kSearchWindowPx, int(p.y) - kSearchWindowPx, 2 * kSearchWindowPx, 2 * kSearchWindowPx) &
          cv::Rect(0, 0, imgs[v].cols, imgs[v].rows);
      if (so.region->area() == 0) continue;
      const auto found = match::find_matches(models[v], imgs[v], so);
      if (found.empty()) continue;
      out[v].points.push_back({s, cv::Point2d(found[0].x, found[0].y) - offset_px[v]});
    }
  }
  std::vector<AffineFit> fits;
  std::vector<geometry::ViewGeometry> nominal;
  for (size_t v = 0; v < nv; ++v) {
    if (out[v].points.size() < 9)
      throw InputError("calibration: view " + rig.cameras[v].name + " matched the patch at only " +
                       std::to_string(out[v].points.size()) + " of " + std::to_string(plan.stage_um.size()) +
                       " positions");
    out[v].fit = fit_stage_affine(out[v].points);
    fits.push_back(out[v].fit);
    nominal.push_back(rig.cameras[v].geometry);
  }
  const auto geoms = views_from_fits(fits, nominal, rig.reference_camera());
  for (size_t v = 0; v < nv; ++v) out[v].geometry = geoms[v];
  return out;
}

}  // namespace multiscope::rig
