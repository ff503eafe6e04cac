// Relative pose straight from two images: features, matching, then EstimateRelativePose.
// What `camnav relpose` runs.
#pragma once

#include <opencv2/core/mat.hpp>

#include "core/features/features.h"
#include "core/geometry/camera.h"
#include "core/geometry/two_view.h"

namespace camnav {

struct ImagePairOptions {
  FeatureOptions features;
  MatchOptions matching;
  RelativePoseOptions pose;
  // Rounds of matching again along the found pose's epipolar lines (within guided_px, ratio test
  // guided_ratio among the candidates there), each kept when it explains more matches.
  int guided_rounds = 1;
  double guided_px = 3.0;
  double guided_ratio = 0.9;

  ImagePairOptions() {
    features.max_features = 8000;
    pose.ransac_threshold_px = 2.0;
  }
  std::optional<std::string> Check() const;
};

struct ImagePairPose {
  RelativePose pose;
  size_t features1 = 0;
  size_t features2 = 0;
};

ImagePairPose EstimateRelativePoseFromImages(const cv::Mat& image1, const Intrinsics& k1,
                                             const cv::Mat& image2, const Intrinsics& k2,
                                             const ImagePairOptions& options = {});

}  // namespace camnav
