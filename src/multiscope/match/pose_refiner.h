#pragma once
// Sub-pixel, sub-degree pose refinement at full resolution: inverse-
// compositional Gauss-Newton on the model's highest-gradient pixels, with the
// image's gain and offset fitted at every step, so it converges to the pose of
// maximum normalised correlation without interpolating the score surface.
// Quadratic fits of the discrete score (what pyramid matchers usually do) are
// biased by the peak's shape; this is not.
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace multiscope::match {

struct Pose {
  double x = 0, y = 0;   // model centre in the image, px
  double angle_deg = 0;  // counter-clockwise on screen
  double scale = 1.0;    // about the centre
};

// What refine() may move, and how far from its start before it gives up.
struct RefineMotion {
  bool angle = false, scale = false;  // x and y always move
  double max_shift_px = 1.5;
  double max_turn_deg = 0;
  double max_log_scale = 0;  // |ln(scale / start scale)|
  // A pose whose r over the selected pixels is still under this after the
  // first steps is given up (a candidate that cannot beat the matches found).
  double give_up_r = -2;
};

class PoseRefiner {
 public:
  PoseRefiner() = default;
  // values32f/mask8: the full-resolution model; (cx, cy) its centre.
  PoseRefiner(const cv::Mat& values32f, const cv::Mat& mask8, double cx, double cy, int max_points = 4096);

  // Refines `start` on img8, moving x, y and what `motion` allows. Returns
  // nothing when it does not converge, leaves the image, or wanders further
  // than the motion's limits from the start (then the caller keeps its
  // discrete estimate).
  // `gave_up` (when given) says whether it stopped under motion.give_up_r.
  std::optional<Pose> refine(const cv::Mat& img8, const Pose& start, const RefineMotion& motion,
                             bool* gave_up = nullptr) const;
  std::optional<Pose> refine(const cv::Mat& img8, const Pose& start, bool with_angle, double max_shift_px,
                             double max_turn_deg) const {
    return refine(img8, start, RefineMotion{with_angle, false, max_shift_px, max_turn_deg, 0});
  }

  std::size_t points() const { return dx_.size(); }

 private:
  std::optional<Pose> refine_translation(const cv::Mat& img8, const Pose& start, double max_shift_px) const;

  // Dense form for the unrotated model (translation searches): every interior
  // model pixel, row by row, so the bilinear samples share one set of weights
  // and the loop vectorises.
  struct Dense {
    int w = 0, h = 0;
    double cx = 0, cy = 0;
    std::vector<float> m, t, jx, jy;  // weight (0/1), value, gradient; 0 off the support
    double n = 0, t_mean = 0, sum_jx = 0, sum_jy = 0, sum_jxt = 0, sum_jyt = 0;
    cv::Matx22d h_inv;
  } dense_;

  // Per selected model pixel: offset from the centre, value, steepest-descent
  // row (x, y, turn, log scale).
  std::vector<float> dx_, dy_, t_, jx_, jy_, jt_, js_;
  double t_mean_ = 0;
  double t_var_ = 0;                                          // sum of (t - t_mean)^2 over the selected pixels
  double reach_ = 0;                                          // farthest selected pixel from the centre, + 1 px
  double dx_min_ = 0, dx_max_ = 0, dy_min_ = 0, dy_max_ = 0;  // box of the selected offsets
  double sum_j_[4] = {0, 0, 0, 0};                            // sum of each steepest-descent column
  double sum_jt_[4] = {0, 0, 0, 0};                           // ... times the model value
  // Inverse Hessians of the parameter sets: [angle + 2 * scale] for
  // (x, y), (x, y, turn), (x, y, scale), (x, y, turn, scale); 4x4, the
  // unused rows and columns zero.
  cv::Matx44d h_inv_[4];
};

}  // namespace multiscope::match
