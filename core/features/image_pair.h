// Relative pose straight from two images: features, matching, EstimateRelativePose, then the
// inliers refined by their patches and the pose estimated again.
// What `camnav relpose` runs.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/features/features.h"
#include "core/features/patch_refine.h"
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
  // Wide baselines (ASIFT's simulated tilts, about the vertical axis only): when the images as
  // they are give fewer than views_below_inliers inliers or no pose, each image is also seen
  // compressed sideways by each of view_tilts, as an upright camera turned about the vertical
  // sees a facade foreshortened. The views' features, their keypoints mapped back to the image,
  // are matched all together (the ratio test then also rejects what two views of one image
  // explain alike) and the pose estimated again; it is kept when it explains more matches.
  // Empty view_tilts: off.
  std::vector<double> view_tilts = {1.4142135623730951, 2.0};
  int views_below_inliers = 150;
  // The found pose's inliers pinned to sub-pixel correspondences by aligning patches around them
  // (RefineMatchesByPatches), and the pose estimated again from them, kept when one is found.
  bool refine_by_patches = true;
  PatchRefineOptions patches;

  ImagePairOptions() {
    features.max_features = 8000;
    pose.ransac_threshold_px = 2.0;
    pose.ransac_restarts = 8;
  }
  std::optional<std::string> Check() const;
};

struct ImagePairPose {
  RelativePose pose;
  size_t features1 = 0;  // over every view used
  size_t features2 = 0;
  int views = 1;    // views of each image the pose came from (1: the images as they are)
  int refined = 0;  // matches moved by their patches (0 when the patches did not give a pose)
};

ImagePairPose EstimateRelativePoseFromImages(const cv::Mat& image1, const Intrinsics& k1,
                                             const cv::Mat& image2, const Intrinsics& k2,
                                             const ImagePairOptions& options = {});

}  // namespace camnav
