#include "core/features/image_pair.h"

namespace camnav {

std::optional<std::string> ImagePairOptions::Check() const {
  if (auto bad = features.Check()) return "features: " + *bad;
  if (auto bad = matching.Check()) return "matching: " + *bad;
  if (auto bad = pose.Check()) return "pose: " + *bad;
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
  return out;
}

}  // namespace camnav
