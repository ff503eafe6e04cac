// Sub-pixel correspondences: each match's pixel moved to where a patch around it aligns best with
// a patch around its partner. Keypoints found at a coarse scale of the image pyramid are off by a
// pixel or more; two views of the same surface pin the correspondence to a tenth of a pixel.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

namespace camnav {

struct PatchRefineOptions {
  int radius_px = 10;   // patches of 2 radius + 1 pixels square, in the coarser view's pixels
  int neighbours = 12;  // nearest other matches the local affine map between the views is fitted to
  double min_correlation =
      0.8;  // ECC's correlation coefficient below which a match is left as it was
  double max_shift_px =
      2.5;  // a larger move (in the coarser view's pixels) is taken as a wrong alignment

  std::optional<std::string> Check() const;
};

struct PatchRefineResult {
  int tried = 0;  // matches with a local affine map
  int moved = 0;  // matches whose patches aligned
};

// Refines the matches with use[i] set. For each, the affine map from image 1 to image 2 near it
// is fitted to its neighbours among those matches; the finer of the two views there is blurred to
// the coarser one's scale and warped into its frame, and an affine ECC alignment of the two
// patches moves the match's pixel in the finer view (pixels1[i] or pixels2[i]). Single-channel
// 8-bit images; matches too near a border or whose patches do not align are left as they were.
PatchRefineResult RefineMatchesByPatches(const cv::Mat& image1, const cv::Mat& image2,
                                         const std::vector<bool>& use,
                                         std::vector<Eigen::Vector2d>& pixels1,
                                         std::vector<Eigen::Vector2d>& pixels2,
                                         const PatchRefineOptions& options = {});

}  // namespace camnav
