// The attitude's heading tied to the floor by fixes, on offsets drawn from known drifts.
#include "core/vo/heading_reference.h"

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace camnav {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Matrix3d Yaw(double deg) {
  return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

double WrapDeg(double a) { return std::remainder(a, 360.0); }

// Fixes at 10 a second for `seconds` from t = 0, the offset `offset_deg` + `rate_deg_s` x t
// with white noise of `noise_deg`.
HeadingReference Fixed(double offset_deg, double rate_deg_s, double noise_deg, double seconds,
                       HeadingReferenceOptions o = {}, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_deg);
  HeadingReference h(o);
  for (int i = 0; i <= static_cast<int>(seconds * 10); ++i) {
    const double t = 0.1 * i;
    h.Add(t, Yaw(offset_deg + rate_deg_s * t + noise(rng)));
  }
  return h;
}

TEST(HeadingReference, YawIsTheTurnAboutTheVertical) {
  EXPECT_NEAR(YawRad(Yaw(30.0)) / kDeg, 30.0, 1e-9);
  EXPECT_NEAR(YawRad(Yaw(-170.0)) / kDeg, -170.0, 1e-9);
  // A tilt of a few degrees about a level axis barely moves it.
  const Eigen::Matrix3d tilted =
      Yaw(30.0) * Eigen::AngleAxisd(2.0 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(YawRad(tilted) / kDeg, 30.0, 0.05);
}

TEST(HeadingReference, AFixsCameraComesBackFromItsAttitude) {
  // A camera facing 70 degrees, tilted 20 degrees down, and an attitude whose reference is turned
  // 40 degrees from the floor's: the fix's offset predicts the camera's rotation from the
  // attitude again.
  const Eigen::Matrix3d floor_from_cam =
      Yaw(70.0) * Eigen::AngleAxisd(-20.0 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Quaterniond ref_from_cam(Yaw(-40.0) * floor_from_cam);
  HeadingReference h;
  h.Add(1.0, FloorFromRef(floor_from_cam.transpose(), ref_from_cam));
  const std::optional<HeadingPrediction> p = h.Predict(1.0);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->floor_from_ref_yaw_rad / kDeg, 40.0, 1e-9);
  EXPECT_LT((p->FloorFromCam(ref_from_cam) - floor_from_cam).norm(), 1e-9);
}

TEST(HeadingReference, NothingBeforeTheFirstFix) {
  HeadingReference h;
  EXPECT_FALSE(h.Predict(1.0));
  h.Add(0.0, Yaw(10.0));
  const auto p = h.Predict(0.0);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->floor_from_ref_yaw_rad / kDeg, 10.0, 1e-9);
  EXPECT_NEAR(p->sigma_rad / kDeg, 0.5, 1e-9);  // one fix's sigma
  // After 10 s the rate's prior (0.3 degrees a second) dominates.
  EXPECT_NEAR(h.Predict(10.0)->sigma_rad / kDeg, std::hypot(0.5, 3.0), 1e-6);
}

TEST(HeadingReference, TheDriftRateIsFittedAndExtrapolated) {
  // 10 s of fixes, the gyroscope drifting 0.4 degrees a second: 8 s later it has drifted 7.2.
  const HeadingReference h = Fixed(25.0, 0.4, 0.5, 10.0);
  const auto p = h.Predict(18.0);
  ASSERT_TRUE(p);
  EXPECT_NEAR(WrapDeg(p->floor_from_ref_yaw_rad / kDeg - (25.0 + 0.4 * 18.0)), 0.0, 0.4);
  // Without the fit (the offset of the last fix alone) it would be 3.2 off.
  EXPECT_LT(p->sigma_rad / kDeg, 0.5);
  EXPECT_GT(p->sigma_rad, h.Predict(10.0)->sigma_rad);  // grows beyond the fixes
}

TEST(HeadingReference, OffsetsAcrossTheDatelineFit) {
  const HeadingReference h = Fixed(179.0, 0.3, 0.2, 10.0);  // 179 -> 182 = -178
  const auto p = h.Predict(12.0);
  ASSERT_TRUE(p);
  EXPECT_NEAR(WrapDeg(p->floor_from_ref_yaw_rad / kDeg - (179.0 + 0.3 * 12.0)), 0.0, 0.3);
}

TEST(HeadingReference, AFixTurnedAwayIsLeftOut) {
  HeadingReference h = Fixed(5.0, 0.0, 0.2, 5.0);
  EXPECT_EQ(h.inliers(), 51u);
  h.Add(5.1, Yaw(35.0));  // a sign's pose found 30 degrees turned
  EXPECT_EQ(h.fixes(), 52u);
  EXPECT_EQ(h.inliers(), 51u);
  EXPECT_NEAR(h.Predict(5.1)->floor_from_ref_yaw_rad / kDeg, 5.0, 0.2);
}

TEST(HeadingReference, TwoFixesThatDisagreeGiveNoReference) {
  HeadingReference h;
  h.Add(0.0, Yaw(0.0));
  h.Add(0.1, Yaw(20.0));
  EXPECT_FALSE(h.Predict(0.2));
}

TEST(HeadingReference, OldFixesLeaveTheWindow) {
  HeadingReferenceOptions o;
  o.window_s = 5.0;
  HeadingReference h = Fixed(0.0, 0.0, 0.1, 20.0, o);
  EXPECT_EQ(h.fixes(), 51u);
  // A jump of the gyroscope's reference (restarted): the new offset replaces the old once the
  // old fixes are out of the window.
  for (int i = 1; i <= 60; ++i) h.Add(20.0 + 0.1 * i, Yaw(10.0));
  EXPECT_NEAR(h.Predict(26.0)->floor_from_ref_yaw_rad / kDeg, 10.0, 1e-6);
}

TEST(HeadingReference, AClockThatGoesBackStartsAgain) {
  HeadingReference h = Fixed(0.0, 0.0, 0.1, 3.0);
  h.Add(1.0, Yaw(40.0));
  EXPECT_EQ(h.fixes(), 1u);
  EXPECT_NEAR(h.Predict(1.0)->floor_from_ref_yaw_rad / kDeg, 40.0, 1e-9);
}

TEST(HeadingReference, OffOrNotFiniteAddsNothing) {
  HeadingReferenceOptions o;
  o.window_s = 0.0;
  HeadingReference off(o);
  off.Add(0.0, Yaw(1.0));
  EXPECT_FALSE(off.Predict(0.0));
  HeadingReference h;
  h.Add(std::numeric_limits<double>::quiet_NaN(), Yaw(1.0));
  Eigen::Matrix3d bad = Yaw(1.0);
  bad(0, 0) = std::numeric_limits<double>::infinity();
  h.Add(0.0, bad);
  EXPECT_EQ(h.fixes(), 0u);
  EXPECT_FALSE(h.Predict(std::numeric_limits<double>::quiet_NaN()));
  h.Add(0.0, Yaw(1.0));
  h.Clear();
  EXPECT_FALSE(h.Predict(0.0));
}

TEST(HeadingReference, OptionsAreChecked) {
  EXPECT_FALSE(HeadingReferenceOptions{}.Check());
  const auto message = [](auto set) {
    HeadingReferenceOptions o;
    set(o);
    return o.Check().value_or("");
  };
  EXPECT_EQ(message([](auto& o) { o.window_s = -1.0; }), "window_s must be >= 0");
  EXPECT_EQ(message([](auto& o) { o.fix_sigma_deg = 0.0; }), "fix_sigma_deg must be > 0");
  EXPECT_EQ(message([](auto& o) { o.rate_sigma_deg_s = 0.0; }), "rate_sigma_deg_s must be > 0");
  EXPECT_EQ(message([](auto& o) { o.outlier_deg = 0.0; }), "outlier_deg must be > 0");
}

}  // namespace
}  // namespace camnav
