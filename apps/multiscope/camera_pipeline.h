#pragma once
// Each camera's noise-exclusion pipeline from the rig config, applied to its
// frames (one filter::Pipeline per camera: pipelines keep FFT plans).
#include <opencv2/core.hpp>
#include <vector>

#include "multiscope/filter/pipeline.h"
#include "multiscope/rig/rig_config.h"

namespace multiscope::cli {

class CameraPipelines {
 public:
  explicit CameraPipelines(const rig::RigConfig& rig) {
    for (const auto& c : rig.cameras) pipelines_.push_back(filter::Pipeline::parse(c.pipeline));
  }
  std::vector<cv::Mat> apply(const std::vector<cv::Mat>& views) {
    std::vector<cv::Mat> out;
    for (size_t v = 0; v < views.size() && v < pipelines_.size(); ++v) out.push_back(pipelines_[v].apply(views[v]));
    return out;
  }

 private:
  std::vector<filter::Pipeline> pipelines_;
};

}  // namespace multiscope::cli
