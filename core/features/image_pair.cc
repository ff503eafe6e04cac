#include "core/features/image_pair.h"

#include <cmath>
#include <limits>

#include <opencv2/core.hpp>

namespace camnav {
namespace {

// Matches along the epipolar lines of `pose`: each feature of image 1 against the features of
// image 2 within `max_px` of its line, with the ratio test among those only. Wide baselines keep
// few matches under the global ratio test; near the line most ambiguity is gone.
std::vector<std::pair<size_t, size_t>> GuidedMatches(const Features& f1, const Intrinsics& k1,
                                                     const Features& f2, const Intrinsics& k2,
                                                     const RelativePose& pose,
                                                     const ImagePairOptions& options) {
  const Eigen::Matrix3d e = Skew(pose.translation) * pose.rotation;
  std::vector<Eigen::Vector3d> x2(f2.size());
  for (size_t j = 0; j < f2.size(); ++j) {
    x2[j] = RayThroughPixel(k2, Eigen::Vector2d(f2.keypoints[j].pt.x, f2.keypoints[j].pt.y));
  }
  const double focal2 = 0.5 * (k2.fx + k2.fy);
  const int norm = f1.binary() ? cv::NORM_HAMMING : cv::NORM_L2;
  // Mutual: of the features of image 1 choosing the same feature of image 2, the nearest wins.
  std::vector<double> best_for_j(f2.size(), std::numeric_limits<double>::max());
  std::vector<long> owner(f2.size(), -1);
  for (size_t i = 0; i < f1.size(); ++i) {
    const Eigen::Vector3d x1 =
        RayThroughPixel(k1, Eigen::Vector2d(f1.keypoints[i].pt.x, f1.keypoints[i].pt.y));
    const Eigen::Vector3d line = e * x1;
    const double scale = std::hypot(line.x(), line.y());
    if (scale < 1e-12) continue;
    double best = std::numeric_limits<double>::max(), second = best;
    size_t best_j = 0;
    for (size_t j = 0; j < f2.size(); ++j) {
      if (std::abs(x2[j].dot(line)) / scale * focal2 > options.guided_px) continue;
      const double d = cv::norm(f1.descriptors.row(static_cast<int>(i)),
                                f2.descriptors.row(static_cast<int>(j)), norm);
      if (d < best) {
        second = best;
        best = d;
        best_j = j;
      } else if (d < second) {
        second = d;
      }
    }
    if (best == std::numeric_limits<double>::max()) continue;
    if (f1.binary() && best > options.matching.max_hamming) continue;
    if (second != std::numeric_limits<double>::max() && best >= options.guided_ratio * second) {
      continue;
    }
    if (best < best_for_j[best_j]) {
      best_for_j[best_j] = best;
      owner[best_j] = static_cast<long>(i);
    }
  }
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t j = 0; j < f2.size(); ++j) {
    if (owner[j] >= 0) out.emplace_back(static_cast<size_t>(owner[j]), j);
  }
  return out;
}

}  // namespace

std::optional<std::string> ImagePairOptions::Check() const {
  if (auto bad = features.Check()) return "features: " + *bad;
  if (auto bad = matching.Check()) return "matching: " + *bad;
  if (auto bad = pose.Check()) return "pose: " + *bad;
  if (guided_rounds < 0 || guided_rounds > 5) return "guided_rounds must be in [0, 5]";
  if (!(guided_px > 0)) return "guided_px must be > 0";
  if (!(guided_ratio > 0 && guided_ratio <= 1)) return "guided_ratio must be in (0, 1]";
  return std::nullopt;
}

ImagePairPose EstimateRelativePoseFromImages(const cv::Mat& image1, const Intrinsics& k1,
                                             const cv::Mat& image2, const Intrinsics& k2,
                                             const ImagePairOptions& options) {
  ImagePairPose out;
  if (const auto bad = options.Check()) {
    out.pose.failure = "BAD_OPTIONS";
    out.pose.message = *bad;
    return out;
  }
  const Features f1 = ExtractFeatures(image1, options.features);
  const Features f2 = ExtractFeatures(image2, options.features);
  out.features1 = f1.size();
  out.features2 = f2.size();
  std::vector<Eigen::Vector2d> p1, p2;
  for (const Match& m : MatchFeatures(f1, f2, options.matching)) {
    const cv::Point2f& a = f1.keypoints[static_cast<size_t>(m.query)].pt;
    const cv::Point2f& b = f2.keypoints[static_cast<size_t>(m.train)].pt;
    p1.emplace_back(a.x, a.y);
    p2.emplace_back(b.x, b.y);
  }
  out.pose = EstimateRelativePose(p1, k1, p2, k2, options.pose);
  for (int round = 0; round < options.guided_rounds && out.pose.ok; ++round) {
    std::vector<Eigen::Vector2d> g1, g2;
    for (const auto& [i, j] : GuidedMatches(f1, k1, f2, k2, out.pose, options)) {
      g1.emplace_back(f1.keypoints[i].pt.x, f1.keypoints[i].pt.y);
      g2.emplace_back(f2.keypoints[j].pt.x, f2.keypoints[j].pt.y);
    }
    RelativePose guided = EstimateRelativePose(g1, k1, g2, k2, options.pose);
    // Keep the guided pose only when it explains more matches.
    if (!guided.ok || guided.inliers <= out.pose.inliers) break;
    out.pose = std::move(guided);
  }
  return out;
}

}  // namespace camnav
