#include "core/geometry/two_view.h"

#include <algorithm>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

namespace camnav {
namespace {

struct Pair {
  std::vector<Eigen::Vector2d> p1, p2;
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
};

// Random points in front of two cameras with different intrinsics; `noise_px` Gaussian noise
// on the pixels of both, `outliers` of them replaced by random pixels.
Pair MakePair(const Intrinsics& k1, const Intrinsics& k2, double noise_px, double outlier_share,
              uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, noise_px > 0 ? noise_px : 1.0);
  Pair out;
  out.r = Eigen::AngleAxisd(0.35, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  const Eigen::Vector3d c2(1.5, 0.2, 0.4);  // camera 2's centre in camera 1's frame
  out.t = -(out.r * c2);
  while (out.p1.size() < 300) {
    const Eigen::Vector3d x(3 * u(rng), 2 * u(rng), 6 + 3 * u(rng));
    const auto a = ProjectToPixel(k1, x);
    const auto b = ProjectToPixel(k2, out.r * x + out.t);
    if (!a || !b || !k1.Contains(*a) || !k2.Contains(*b)) continue;
    Eigen::Vector2d pa = *a, pb = *b;
    if (noise_px > 0) {
      pa += Eigen::Vector2d(n(rng), n(rng));
      pb += Eigen::Vector2d(n(rng), n(rng));
    }
    if (std::uniform_real_distribution<double>(0, 1)(rng) < outlier_share) {
      pb = Eigen::Vector2d((u(rng) + 1) * 0.5 * k2.width, (u(rng) + 1) * 0.5 * k2.height);
    }
    out.p1.push_back(pa);
    out.p2.push_back(pb);
  }
  return out;
}

Intrinsics Phone() { return Intrinsics::FromFieldOfView(1280, 720, 66); }
Intrinsics Cctv() {
  Intrinsics k = Intrinsics::FromFieldOfView(1920, 1080, 90);
  k.cx = 950;
  k.cy = 548;
  k.distortion = {-0.08, 0.01, 0.0005, -0.0003, 0};
  return k;
}

TEST(RelativePose, ExactCorrespondencesGiveThePose) {
  const Pair p = MakePair(Phone(), Cctv(), 0.0, 0.0, 1);
  const RelativePose pose = EstimateRelativePose(p.p1, Phone(), p.p2, Cctv());
  ASSERT_TRUE(pose.ok) << pose.failure << ": " << pose.message;
  EXPECT_LT((pose.rotation - p.r).norm(), 1e-6);
  EXPECT_LT((pose.translation - p.t.normalized()).norm(), 1e-6);
  EXPECT_EQ(pose.inliers, 300);
}

TEST(RelativePose, NoiseAndOutliersStayWithinBounds) {
  const Pair p = MakePair(Phone(), Cctv(), 0.7, 0.3, 2);
  const RelativePose pose = EstimateRelativePose(p.p1, Phone(), p.p2, Cctv());
  ASSERT_TRUE(pose.ok) << pose.message;
  EXPECT_LT(RotationAngleDeg(pose.rotation, p.r), 0.2);
  EXPECT_LT(DirectionAngleDeg(pose.translation, p.t), 1.0);
  EXPECT_GT(pose.inliers, 140);  // of about 210 true matches, noise 0.7 px, threshold 1 px
  EXPECT_LT(pose.median_error_px, 1.0);
}

TEST(RelativePose, RefusesTooFewMatches) {
  const Pair p = MakePair(Phone(), Cctv(), 0.0, 0.0, 3);
  const std::vector<Eigen::Vector2d> a(p.p1.begin(), p.p1.begin() + 10);
  const std::vector<Eigen::Vector2d> b(p.p2.begin(), p.p2.begin() + 10);
  const RelativePose pose = EstimateRelativePose(a, Phone(), b, Cctv());
  EXPECT_FALSE(pose.ok);
  EXPECT_EQ(pose.failure, "TOO_FEW_MATCHES");
}

TEST(RelativePose, RefusesPureNoise) {
  Pair p = MakePair(Phone(), Cctv(), 0.0, 1.0, 4);  // every match an outlier
  const RelativePose pose = EstimateRelativePose(p.p1, Phone(), p.p2, Cctv());
  EXPECT_FALSE(pose.ok && pose.inliers > 60) << pose.inliers << " inliers from noise";
}

TEST(RelativePose, RefusesBadOptions) {
  const Pair p = MakePair(Phone(), Cctv(), 0.0, 0.0, 5);
  RelativePoseOptions options;
  options.confidence = 2.0;
  const RelativePose pose = EstimateRelativePose(p.p1, Phone(), p.p2, Cctv(), options);
  EXPECT_EQ(pose.failure, "BAD_OPTIONS");
}

// What ransac_restarts minimises: squared Sampson distances in pixels, each capped at cap_px^2.
double TruncatedCostPx(const Pair& p, const Intrinsics& k1, const Intrinsics& k2,
                       const RelativePose& pose, double cap_px) {
  const double focal = 0.25 * (k1.fx + k1.fy + k2.fx + k2.fy);
  const Eigen::Matrix3d e = Skew(pose.translation) * pose.rotation;
  double cost = 0.0;
  for (size_t i = 0; i < p.p1.size(); ++i) {
    const double d =
        focal * SampsonDistance(e, RayThroughPixel(k1, p.p1[i]), RayThroughPixel(k2, p.p2[i]));
    cost += std::min(d * d, cap_px * cap_px);
  }
  return cost;
}

TEST(RelativePose, RestartsKeepTheLowestTruncatedCostAndRepeat) {
  RelativePoseOptions one, eight;
  one.ransac_threshold_px = eight.ransac_threshold_px = 2.0;
  eight.ransac_restarts = 8;
  const Pair exact = MakePair(Phone(), Cctv(), 0.0, 0.0, 21);
  const RelativePose e8 = EstimateRelativePose(exact.p1, Phone(), exact.p2, Cctv(), eight);
  ASSERT_TRUE(e8.ok) << e8.message;
  EXPECT_LT(RotationAngleDeg(e8.rotation, exact.r), 1e-6);
  EXPECT_LT(DirectionAngleDeg(e8.translation, exact.t), 1e-6);
  for (uint64_t seed = 22; seed < 27; ++seed) {
    const Pair p = MakePair(Phone(), Cctv(), 0.8, 0.5, seed);
    const RelativePose a = EstimateRelativePose(p.p1, Phone(), p.p2, Cctv(), one);
    const RelativePose b = EstimateRelativePose(p.p1, Phone(), p.p2, Cctv(), eight);
    ASSERT_TRUE(a.ok && b.ok) << a.message << b.message;
    // The first run is one of the eight, so the kept pose costs no more than it.
    EXPECT_LE(TruncatedCostPx(p, Phone(), Cctv(), b, 1.0),
              TruncatedCostPx(p, Phone(), Cctv(), a, 1.0) + 1e-9)
        << seed;
    EXPECT_LT(RotationAngleDeg(b.rotation, p.r), 0.5) << seed;
    EXPECT_LT(DirectionAngleDeg(b.translation, p.t), 2.0) << seed;
    const RelativePose again = EstimateRelativePose(p.p1, Phone(), p.p2, Cctv(), eight);
    EXPECT_EQ(again.rotation, b.rotation) << seed;
    EXPECT_EQ(again.inliers, b.inliers) << seed;
  }
  RelativePoseOptions bad;
  bad.ransac_restarts = 0;
  EXPECT_TRUE(bad.Check().has_value());
  bad.ransac_restarts = 65;
  EXPECT_TRUE(bad.Check().has_value());
}

TEST(TranslationGivenRotation, ExactCorrespondencesGiveTheDirection) {
  const Pair p = MakePair(Phone(), Cctv(), 0.0, 0.0, 11);
  const RelativePose pose = EstimateTranslationGivenRotation(p.p1, Phone(), p.p2, Cctv(), p.r);
  ASSERT_TRUE(pose.ok) << pose.failure << ": " << pose.message;
  EXPECT_LT((pose.translation - p.t.normalized()).norm(), 1e-6);
  EXPECT_EQ(pose.inliers, 300);
  // Two correspondences are enough.
  const std::vector<Eigen::Vector2d> a(p.p1.begin(), p.p1.begin() + 2);
  const std::vector<Eigen::Vector2d> b(p.p2.begin(), p.p2.begin() + 2);
  RelativePoseOptions two;
  two.min_inliers = 2;
  const RelativePose few = EstimateTranslationGivenRotation(a, Phone(), b, Cctv(), p.r, two);
  ASSERT_TRUE(few.ok) << few.message;
  EXPECT_LT((few.translation - p.t.normalized()).norm(), 1e-6);
}

TEST(TranslationGivenRotation, NoiseOutliersAndAGyroscopesErrorStayWithinBounds) {
  const Pair p = MakePair(Phone(), Cctv(), 0.7, 0.3, 12);
  // The rotation off by 0.1 degrees, as a gyroscope's over a frame or two.
  const Eigen::Matrix3d off =
      Eigen::AngleAxisd(0.1 * M_PI / 180, Eigen::Vector3d(0.3, 1, 0.2).normalized()) * p.r;
  const RelativePose pose = EstimateTranslationGivenRotation(p.p1, Phone(), p.p2, Cctv(), off);
  ASSERT_TRUE(pose.ok) << pose.message;
  EXPECT_LT(DirectionAngleDeg(pose.translation, p.t), 2.0);
  EXPECT_GT(pose.inliers, 140);
  EXPECT_LT(pose.median_error_px, 1.0);
  // The sign is the one that puts the points in front: the opposite motion gives -t.
  const Eigen::Matrix3d back = p.r.transpose();
  const RelativePose reverse = EstimateTranslationGivenRotation(p.p2, Cctv(), p.p1, Phone(), back);
  ASSERT_TRUE(reverse.ok) << reverse.message;
  EXPECT_LT(DirectionAngleDeg(reverse.translation, -(back * p.t)), 2.0);
}

TEST(TranslationGivenRotation, RefusesTooFewMatchesNoiseAndBadOptions) {
  const Pair p = MakePair(Phone(), Cctv(), 0.0, 0.0, 13);
  const std::vector<Eigen::Vector2d> a(p.p1.begin(), p.p1.begin() + 10);
  const std::vector<Eigen::Vector2d> b(p.p2.begin(), p.p2.begin() + 10);
  EXPECT_EQ(EstimateTranslationGivenRotation(a, Phone(), b, Cctv(), p.r).failure,
            "TOO_FEW_MATCHES");
  const Pair noise = MakePair(Phone(), Cctv(), 0.0, 1.0, 14);
  const RelativePose random =
      EstimateTranslationGivenRotation(noise.p1, Phone(), noise.p2, Cctv(), noise.r);
  EXPECT_FALSE(random.ok && random.inliers > 60) << random.inliers << " inliers from noise";
  RelativePoseOptions bad;
  bad.ransac_threshold_px = -1;
  EXPECT_EQ(EstimateTranslationGivenRotation(p.p1, Phone(), p.p2, Cctv(), p.r, bad).failure,
            "BAD_OPTIONS");
}

TEST(RelativePose, SampsonDistanceIsZeroOnTheEpipolarLine) {
  const Eigen::Matrix3d r = CamFromFloorRotation(10, 5, 0);
  const Eigen::Vector3d t(0.3, 0.1, -1.0);
  const Eigen::Matrix3d e = Skew(t) * r;
  const Eigen::Vector3d x(0.4, -0.2, 3.0);
  const Eigen::Vector3d y = r * x + t;
  EXPECT_NEAR(SampsonDistance(e, x / x.z(), y / y.z()), 0.0, 1e-12);
  EXPECT_GT(std::abs(SampsonDistance(e, x / x.z(), y / y.z() + Eigen::Vector3d(0.01, 0, 0))), 1e-4);
}

TEST(Geometry, RayThroughPixelInvertsProjection) {
  const Intrinsics k = Cctv();
  for (const Eigen::Vector3d& x :
       {Eigen::Vector3d(0.5, -0.3, 2.0), Eigen::Vector3d(-1, 0.6, 1.5)}) {
    const auto px = ProjectToPixel(k, x);
    ASSERT_TRUE(px);
    EXPECT_LT((RayThroughPixel(k, *px) - x / x.z()).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace camnav
