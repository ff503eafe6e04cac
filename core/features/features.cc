#include "core/features/features.h"

#include <algorithm>
#include <map>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace camnav {
namespace {

// Keeps at most `budget` keypoints, spread over a grid, strongest first in each cell.
std::vector<size_t> SpreadEvenly(const std::vector<cv::KeyPoint>& kps, cv::Size size, int cols,
                                 int rows, size_t budget) {
  std::vector<std::vector<size_t>> per_cell(static_cast<size_t>(cols * rows));
  for (size_t i = 0; i < kps.size(); ++i) {
    const int cx = std::clamp(
        static_cast<int>(static_cast<double>(kps[i].pt.x) * cols / size.width), 0, cols - 1);
    const int cy = std::clamp(
        static_cast<int>(static_cast<double>(kps[i].pt.y) * rows / size.height), 0, rows - 1);
    per_cell[static_cast<size_t>(cy * cols + cx)].push_back(i);
  }
  for (auto& c : per_cell) {
    std::sort(c.begin(), c.end(),
              [&](size_t a, size_t b) { return kps[a].response > kps[b].response; });
  }
  // Round robin over the cells: each takes its next strongest until the budget is spent.
  std::vector<size_t> kept;
  kept.reserve(std::min(kps.size(), budget));
  for (size_t rank = 0; kept.size() < budget; ++rank) {
    bool any = false;
    for (const auto& c : per_cell) {
      if (rank < c.size()) {
        kept.push_back(c[rank]);
        any = true;
        if (kept.size() == budget) break;
      }
    }
    if (!any) break;
  }
  return kept;
}

}  // namespace

std::optional<FeatureType> ParseFeatureType(const std::string& name) {
  if (name == "brisk") return FeatureType::kBrisk;
  if (name == "orb") return FeatureType::kOrb;
  if (name == "sift") return FeatureType::kSift;
  return std::nullopt;
}

const char* FeatureTypeName(FeatureType type) {
  switch (type) {
    case FeatureType::kBrisk:
      return "brisk";
    case FeatureType::kOrb:
      return "orb";
    case FeatureType::kSift:
      return "sift";
  }
  return "brisk";
}

std::optional<std::string> FeatureOptions::Check() const {
  if (max_features < 8 || max_features > 100000) return "max_features must be in [8, 100000]";
  if (grid_cols < 1 || grid_rows < 1 || grid_cols > 64 || grid_rows > 64) {
    return "grid_cols and grid_rows must be in [1, 64]";
  }
  if (brisk_threshold < 1 || brisk_threshold > 255) return "brisk_threshold must be in [1, 255]";
  if (min_features < 0) return "min_features must be >= 0";
  if (min_features > 0 && (brisk_min_threshold < 1 || brisk_min_threshold > brisk_threshold)) {
    return "brisk_min_threshold must be in [1, brisk_threshold]";
  }
  if (brisk_octaves < 0 || brisk_octaves > 8) return "brisk_octaves must be in [0, 8]";
  return std::nullopt;
}

std::optional<std::string> MatchOptions::Check() const {
  if (!(ratio > 0.0) || ratio > 1.0) return "ratio must be in (0, 1]";
  if (max_hamming < 1) return "max_hamming must be >= 1";
  return std::nullopt;
}

namespace {

// BRISK builds a ~47 MB table of its sampling pattern at every scale and rotation when created:
// create it once per thread and number of octaves, not once per frame (that cost 120 ms a
// frame); the threshold is set before each use.
cv::Ptr<cv::BRISK> Brisk(int threshold, int octaves) {
  thread_local std::map<int, cv::Ptr<cv::BRISK>> cache;
  auto& detector = cache[octaves];
  if (!detector) detector = cv::BRISK::create(threshold, octaves);
  detector->setThreshold(threshold);
  return detector;
}

}  // namespace

Features ExtractFeatures(const cv::Mat& image, const FeatureOptions& options, const cv::Mat& mask) {
  Features out;
  out.type = options.type;
  if (image.empty()) return out;
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  cv::Ptr<cv::Feature2D> detector;
  // Detect more than needed, then keep an even spread of the strongest.
  const int over = options.max_features * 3;
  switch (options.type) {
    case FeatureType::kBrisk:
      detector = Brisk(options.brisk_threshold, options.brisk_octaves);
      break;
    case FeatureType::kOrb:
      detector = cv::ORB::create(over);
      break;
    case FeatureType::kSift:
      detector = cv::SIFT::create(over);
      break;
  }
  std::vector<cv::KeyPoint> all;
  detector->detect(grey, all, mask);
  if (options.type == FeatureType::kBrisk) {
    for (int threshold = options.brisk_threshold / 2;
         static_cast<int>(all.size()) < options.min_features &&
         threshold >= options.brisk_min_threshold;
         threshold /= 2) {
      detector = Brisk(threshold, options.brisk_octaves);
      detector->detect(grey, all, mask);
    }
  }
  const std::vector<size_t> kept =
      SpreadEvenly(all, grey.size(), options.grid_cols, options.grid_rows,
                   static_cast<size_t>(options.max_features));
  std::vector<cv::KeyPoint> selected;
  selected.reserve(kept.size());
  for (size_t i : kept) selected.push_back(all[i]);
  detector->compute(grey, selected, out.descriptors);
  out.keypoints = std::move(selected);
  return out;
}

Features SelectRows(const Features& features, const std::vector<size_t>& rows) {
  Features out;
  out.type = features.type;
  out.keypoints.reserve(rows.size());
  if (!rows.empty()) {
    out.descriptors.create(static_cast<int>(rows.size()), features.descriptors.cols,
                           features.descriptors.type());
  }
  for (size_t k = 0; k < rows.size(); ++k) {
    out.keypoints.push_back(features.keypoints[rows[k]]);
    features.descriptors.row(static_cast<int>(rows[k]))
        .copyTo(out.descriptors.row(static_cast<int>(k)));
  }
  return out;
}

Features SelectInPolygon(const Features& features, const std::vector<cv::Point2f>& polygon) {
  std::vector<size_t> rows;
  for (size_t i = 0; i < features.keypoints.size(); ++i) {
    if (cv::pointPolygonTest(polygon, features.keypoints[i].pt, false) >= 0) rows.push_back(i);
  }
  return SelectRows(features, rows);
}

std::vector<Match> MatchFeatures(const Features& a, const Features& b,
                                 const MatchOptions& options) {
  std::vector<Match> out;
  // Features of different kinds do not match (and their descriptors cannot be compared).
  if (a.size() < 1 || b.size() < 2 || a.type != b.type ||
      a.descriptors.type() != b.descriptors.type() || a.descriptors.cols != b.descriptors.cols) {
    return out;
  }
  const int norm = a.binary() ? cv::NORM_HAMMING : cv::NORM_L2;
  cv::BFMatcher matcher(norm, false);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(a.descriptors, b.descriptors, knn, 2);
  std::vector<int> best_for_b;
  if (options.mutual) {
    std::vector<cv::DMatch> back;
    matcher.match(b.descriptors, a.descriptors, back);
    best_for_b.assign(b.size(), -1);
    for (const auto& m : back) best_for_b[static_cast<size_t>(m.queryIdx)] = m.trainIdx;
  }
  for (const auto& pair : knn) {
    if (pair.size() < 2) continue;
    const cv::DMatch& m = pair[0];
    if (static_cast<double>(m.distance) >= options.ratio * static_cast<double>(pair[1].distance))
      continue;
    if (a.binary() && m.distance > static_cast<float>(options.max_hamming)) continue;
    if (options.mutual && best_for_b[static_cast<size_t>(m.trainIdx)] != m.queryIdx) continue;
    out.push_back({m.queryIdx, m.trainIdx, m.distance});
  }
  return out;
}

}  // namespace camnav
