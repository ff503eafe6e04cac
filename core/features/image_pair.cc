#include "core/features/image_pair.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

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

// Features of `image` compressed sideways by `tilt` (ASIFT's simulated tilt: blurred along x by
// 0.8 sqrt(t^2 - 1) first, against aliasing), with the keypoints mapped back to the image's pixels.
Features SidewaysView(const cv::Mat& image, double tilt, const FeatureOptions& options) {
  cv::Mat blurred, view;
  cv::GaussianBlur(image, blurred, cv::Size(0, 0), 0.8 * std::sqrt(tilt * tilt - 1.0), 1e-3);
  const int width = std::max(1, static_cast<int>(std::lround(image.cols / tilt)));
  cv::resize(blurred, view, cv::Size(width, image.rows), 0, 0, cv::INTER_LINEAR);
  Features out = ExtractFeatures(view, options);
  const float scale = static_cast<float>(image.cols) / static_cast<float>(width);
  for (cv::KeyPoint& k : out.keypoints) k.pt.x = (k.pt.x + 0.5f) * scale - 0.5f;
  return out;
}

Features Concatenate(const std::vector<Features>& views) {
  Features out;
  out.type = views.front().type;
  std::vector<cv::Mat> descriptors;
  for (const Features& v : views) {
    out.keypoints.insert(out.keypoints.end(), v.keypoints.begin(), v.keypoints.end());
    if (!v.descriptors.empty()) descriptors.push_back(v.descriptors);
  }
  if (!descriptors.empty()) cv::vconcat(descriptors, out.descriptors);
  return out;
}

// Matches the features (of every view) of image 1 against those of image 2 in one pass, so the
// ratio test also rejects a match another view of the image explains as well, estimates the
// pose, then matches again along its epipolar lines and refines the inliers by their patches.
ImagePairPose PoseFromFeatures(const cv::Mat& image1, const Features& f1, const Intrinsics& k1,
                               const cv::Mat& image2, const Features& f2, const Intrinsics& k2,
                               const ImagePairOptions& options) {
  ImagePairPose out;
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
    p1 = std::move(g1);
    p2 = std::move(g2);
  }
  if (out.pose.ok && options.refine_by_patches) {
    // The inliers' pixels pinned by their patches, then the pose found again from them.
    out.refined =
        RefineMatchesByPatches(image1, image2, out.pose.inlier_mask, p1, p2, options.patches).moved;
    RelativePose refined = EstimateRelativePose(p1, k1, p2, k2, options.pose);
    if (refined.ok) {
      out.pose = std::move(refined);
    } else {
      out.refined = 0;
    }
  }
  return out;
}

}  // namespace

std::optional<std::string> ImagePairOptions::Check() const {
  if (auto bad = features.Check()) return "features: " + *bad;
  if (auto bad = matching.Check()) return "matching: " + *bad;
  if (auto bad = pose.Check()) return "pose: " + *bad;
  if (auto bad = patches.Check()) return "patches: " + *bad;
  if (guided_rounds < 0 || guided_rounds > 5) return "guided_rounds must be in [0, 5]";
  if (!(guided_px > 0)) return "guided_px must be > 0";
  if (!(guided_ratio > 0 && guided_ratio <= 1)) return "guided_ratio must be in (0, 1]";
  if (view_tilts.size() > 4) return "view_tilts: at most 4";
  for (double t : view_tilts) {
    if (!(t > 1 && t <= 8)) return "view_tilts must each be in (1, 8]";
  }
  if (views_below_inliers < 0) return "views_below_inliers must be >= 0";
  return std::nullopt;
}

ImagePairPose EstimateRelativePoseFromImages(const cv::Mat& image1, const Intrinsics& k1,
                                             const cv::Mat& image2, const Intrinsics& k2,
                                             const ImagePairOptions& options) {
  if (const auto bad = options.Check()) {
    ImagePairPose out;
    out.pose.failure = "BAD_OPTIONS";
    out.pose.message = *bad;
    return out;
  }
  std::vector<Features> views1{ExtractFeatures(image1, options.features)};
  std::vector<Features> views2{ExtractFeatures(image2, options.features)};
  ImagePairPose out = PoseFromFeatures(image1, views1[0], k1, image2, views2[0], k2, options);
  if (options.view_tilts.empty() || image1.empty() || image2.empty() ||
      (out.pose.ok && out.pose.inliers >= options.views_below_inliers)) {
    return out;
  }
  for (double tilt : options.view_tilts) {
    views1.push_back(SidewaysView(image1, tilt, options.features));
    views2.push_back(SidewaysView(image2, tilt, options.features));
  }
  ImagePairPose wide =
      PoseFromFeatures(image1, Concatenate(views1), k1, image2, Concatenate(views2), k2, options);
  wide.views = static_cast<int>(views1.size());
  if (wide.pose.ok && (!out.pose.ok || wide.pose.inliers > out.pose.inliers)) return wide;
  return out;
}

}  // namespace camnav
