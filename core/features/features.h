// Local features for matching phone frames against camera frames: BRISK (default), ORB or SIFT,
// spread evenly over the image, and matching with ratio and mutual checks.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace camnav {

enum class FeatureType { kBrisk, kOrb, kSift };

std::optional<FeatureType> ParseFeatureType(const std::string& name);  // "brisk", "orb", "sift"
const char* FeatureTypeName(FeatureType type);

struct FeatureOptions {
  FeatureType type = FeatureType::kBrisk;
  int max_features = 2000;
  // Even spread: the image is cut into grid_cols x grid_rows cells and each keeps at most its
  // share of max_features, strongest first (what a cell does not use goes to the others).
  int grid_cols = 8;
  int grid_rows = 6;
  int brisk_threshold = 20;  // FAST threshold of BRISK; lower finds more corners
  int brisk_octaves = 3;
  // Low-contrast or blurred frames (a plain wall, a quick turn): when BRISK finds fewer than
  // min_features keypoints, it looks again at half the threshold, down to brisk_min_threshold.
  // 0: off.
  int min_features = 0;
  int brisk_min_threshold = 5;

  std::optional<std::string> Check() const;
};

struct Features {
  FeatureType type = FeatureType::kBrisk;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  // one row per keypoint: CV_8U (binary) or CV_32F (SIFT)

  size_t size() const { return keypoints.size(); }
  bool binary() const { return type != FeatureType::kSift; }
};

// Detects and describes features in an 8-bit grey or BGR image; `mask` (optional, CV_8U,
// non-zero = use) restricts where keypoints may be.
Features ExtractFeatures(const cv::Mat& image, const FeatureOptions& options,
                         const cv::Mat& mask = cv::Mat());

// The keypoints (and descriptors) at `rows`, in that order.
Features SelectRows(const Features& features, const std::vector<size_t>& rows);

// Keeps the keypoints (and descriptors) inside a polygon of pixels.
Features SelectInPolygon(const Features& features, const std::vector<cv::Point2f>& polygon);

struct MatchOptions {
  double ratio = 0.8;    // Lowe's ratio test: best / second best distance must be below it
  bool mutual = true;    // keep a match only if each is the other's nearest
  int max_hamming = 90;  // binary descriptors: reject matches farther than this (bits)

  std::optional<std::string> Check() const;
};

struct Match {
  int query = 0;  // index in the first feature set
  int train = 0;  // index in the second
  float distance = 0.0f;
};

// Nearest-neighbour matching of `a` against `b` (brute force; Hamming for binary descriptors).
std::vector<Match> MatchFeatures(const Features& a, const Features& b, const MatchOptions& options);

}  // namespace camnav
