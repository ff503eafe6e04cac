// Relative pose straight from two images: the options' checks and the failures, on images made
// here (the real photos are in tests/data/strecha_intrinsics_test.cc).
#include "core/features/image_pair.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace camnav {
namespace {

TEST(ImagePair, OptionsAreChecked) {
  EXPECT_FALSE(ImagePairOptions().Check().has_value());
  ImagePairOptions o;
  o.view_tilts = {1.0};
  EXPECT_TRUE(o.Check().has_value()) << "a tilt of 1 is the image itself";
  o.view_tilts = {9.0};
  EXPECT_TRUE(o.Check().has_value());
  o.view_tilts = {1.5, 2, 2.5, 3, 3.5};
  EXPECT_TRUE(o.Check().has_value()) << "at most 4 views";
  o.view_tilts.clear();
  EXPECT_FALSE(o.Check().has_value()) << "no views: off";
  o.views_below_inliers = -1;
  EXPECT_TRUE(o.Check().has_value());
  o = ImagePairOptions();
  o.pose.ransac_restarts = 0;
  const Intrinsics k = Intrinsics::FromFieldOfView(320, 240, 60);
  const cv::Mat image(240, 320, CV_8U, cv::Scalar(128));
  const ImagePairPose bad = EstimateRelativePoseFromImages(image, k, image, k, o);
  EXPECT_FALSE(bad.pose.ok);
  EXPECT_EQ(bad.pose.failure, "BAD_OPTIONS");
  EXPECT_NE(bad.pose.message.find("ransac_restarts"), std::string::npos) << bad.pose.message;
}

TEST(ImagePair, ImagesWithNothingToMatchFailWithAReason) {
  const Intrinsics k = Intrinsics::FromFieldOfView(320, 240, 60);
  const cv::Mat plain(240, 320, CV_8U, cv::Scalar(128));
  cv::Mat noise1(240, 320, CV_8U), noise2(240, 320, CV_8U);
  cv::RNG rng(3);
  rng.fill(noise1, cv::RNG::UNIFORM, 0, 256);
  rng.fill(noise2, cv::RNG::UNIFORM, 0, 256);
  // Blank walls have no features; two unrelated noise images have only chance matches. The
  // sideways views are tried too (views_below_inliers) and fail as well.
  for (const auto& [a, b] : {std::pair{plain, plain}, std::pair{noise1, noise2}}) {
    const ImagePairPose result = EstimateRelativePoseFromImages(a, k, b, k);
    EXPECT_FALSE(result.pose.ok);
    EXPECT_FALSE(result.pose.failure.empty());
    EXPECT_FALSE(result.pose.message.empty());
    EXPECT_EQ(result.views, 1) << "a failed fallback reports the images as they are";
  }
  const ImagePairPose empty = EstimateRelativePoseFromImages(cv::Mat(), k, noise1, k);
  EXPECT_FALSE(empty.pose.ok);
  EXPECT_EQ(empty.pose.failure, "TOO_FEW_MATCHES");
}

}  // namespace
}  // namespace camnav
