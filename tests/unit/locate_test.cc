// The pieces of the localization methods that can be checked exactly: the iSAT closed forms,
// levelling by gravity, the Ceres pose refinement and the region alignment.
#include "core/locate/locate.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "core/geometry/rigid3.h"
#include "core/locate/anchor.h"
#include "core/locate/appearance.h"
#include "core/locate/fix.h"
#include "core/locate/isat.h"
#include "core/locate/pose_refine.h"

namespace camnav {
namespace {

TEST(IsatFloorRotation, RecoversTheRotationOfEq8) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  for (int i = 0; i < 50; ++i) {
    const double angle = u(rng);
    const Eigen::Vector2d v(std::cos(u(rng)) * 3, std::sin(u(rng)) * 2 + 0.1);
    const Eigen::Vector2d bc = 1.7 * (Eigen::Rotation2Dd(angle) * v);
    EXPECT_NEAR(std::remainder(IsatFloorRotation(v, bc) - angle, 2 * M_PI), 0.0, 1e-12);
  }
}

TEST(LevelFromPhone, MakesGravityTheYAxisAndKeepsTheHeading) {
  for (double pitch : {-20.0, -5.0, 0.0, 12.0}) {
    for (double roll : {-8.0, 0.0, 4.0}) {
      const Eigen::Matrix3d cam_from_floor = CamFromFloorRotation(37.0, pitch, roll);
      const Eigen::Vector3d gravity = cam_from_floor * Eigen::Vector3d(0, 0, -9.81);
      const Eigen::Matrix3d level = LevelFromPhone(gravity);
      EXPECT_NEAR((level * gravity.normalized() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
      EXPECT_NEAR((level * level.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
      EXPECT_NEAR(level.determinant(), 1.0, 1e-12);
      // The levelled frame faces where the phone faces (heading 37 deg on the floor).
      const Eigen::Matrix3d floor_from_level = cam_from_floor.transpose() * level.transpose();
      const Eigen::Vector3d forward = floor_from_level.col(2);
      EXPECT_NEAR(forward.z(), 0.0, 1e-12);
      EXPECT_NEAR(std::atan2(forward.y(), forward.x()) * 180 / M_PI, 37.0, 1e-9);
    }
  }
}

TEST(CheckGravity, RefusesWhatNoPhoneMeasures) {
  EXPECT_FALSE(CheckGravity(std::nullopt));
  EXPECT_FALSE(CheckGravity(Eigen::Vector3d(0, 9.8, 0.3)));
  EXPECT_TRUE(CheckGravity(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(CheckGravity(Eigen::Vector3d(0, 30, 0)));
  EXPECT_TRUE(CheckGravity(Eigen::Vector3d(0, std::nan(""), 9.8)));
}

struct PlanarScene {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  Rigid3d cam_from_floor;
  Intrinsics k = Intrinsics::FromFieldOfView(1280, 720, 65);
};

// A 2 m x 1 m sign at 12 m: the far, flat case where yaw and sideways position trade off.
PlanarScene FarSign(double noise_px, uint64_t seed) {
  PlanarScene s;
  s.cam_from_floor = CamFromFloor(CamFromFloorRotation(90, -4, 1.5), {10, 0, 1.5});
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> n(0, noise_px);
  for (int i = 0; i < 80; ++i) {
    const Eigen::Vector3d x(10 + u(rng), 12.0, 2.0 + 0.5 * u(rng));
    const auto p = ProjectToPixel(s.k, s.cam_from_floor * x);
    s.points.push_back(x);
    s.pixels.push_back(*p + Eigen::Vector2d(n(rng), n(rng)));
  }
  return s;
}

TEST(RefinePose, ConvergesToTheExactPoseWithoutNoise) {
  const PlanarScene s = FarSign(0.0, 1);
  Rigid3d start = s.cam_from_floor;
  start.rotation =
      Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, 1, 0.2).normalized()) * start.rotation;
  start.translation += Eigen::Vector3d(0.2, -0.1, 0.3);
  const RefinedPose r = RefinePose(s.points, s.pixels, s.k, start, std::nullopt);
  const Eigen::Vector3d centre = CentreInFloor(s.cam_from_floor);
  EXPECT_NEAR((r.position_in_floor - centre).norm(), 0.0, 1e-6);
  EXPECT_LT(r.errors_px[0], 1e-6);
}

TEST(RefinePose, GravityNarrowsTheFarFlatCase) {
  const Eigen::Vector3d centre(10, 0, 1.5);
  double without = 0, with = 0, sigma_without = 0, sigma_with = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const PlanarScene s = FarSign(1.0, seed);
    const Eigen::Vector3d gravity = s.cam_from_floor.rotation * Eigen::Vector3d(0, 0, -9.81);
    const RefinedPose a = RefinePose(s.points, s.pixels, s.k, s.cam_from_floor, std::nullopt);
    const RefinedPose b = RefinePose(s.points, s.pixels, s.k, s.cam_from_floor, gravity);
    without += (a.position_in_floor - centre).squaredNorm();
    with += (b.position_in_floor - centre).squaredNorm();
    sigma_without += a.position_covariance.trace();
    sigma_with += b.position_covariance.trace();
  }
  EXPECT_LT(with, 0.5 * without);
  EXPECT_LT(sigma_with, 0.5 * sigma_without);
  // The covariance is honest: within a factor of 2 of the error it describes.
  EXPECT_GT(sigma_with / with, 0.25);
  EXPECT_LT(sigma_with / with, 4.0);
}

TEST(AlignWarped, RecoversAShiftToASubPixel) {
  cv::Mat camera(480, 640, CV_8UC1);
  cv::RNG(5).fill(camera, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(camera, camera, cv::Size(0, 0), 2.0);
  // The phone sees the camera's image moved by (3.3, -2.6) px and scaled by 1.005.
  const cv::Mat truth = (cv::Mat_<double>(3, 3) << 1.005, 0, 3.3, 0, 1.005, -2.6, 0, 0, 1);
  cv::Mat phone;
  cv::warpPerspective(camera, phone, truth, camera.size(), cv::INTER_CUBIC);
  const std::vector<cv::Point2f> region{{200, 150}, {440, 150}, {440, 330}, {200, 330}};
  const auto h = AlignWarped(camera, cv::Mat::eye(3, 3, CV_64F), region, phone, 8.0, 20);
  ASSERT_TRUE(h);
  for (const auto& q : region) {
    std::vector<cv::Point2f> in{q}, got, want;
    cv::perspectiveTransform(in, got, *h);
    cv::perspectiveTransform(in, want, truth);
    EXPECT_LT(cv::norm(got[0] - want[0]), 0.1);  // from 3.3 to 5.5 px at the start
  }
  // A start far off (more than the allowed shift) is refused, not followed.
  const cv::Mat far = (cv::Mat_<double>(3, 3) << 1, 0, 40, 0, 1, 0, 0, 0, 1);
  EXPECT_FALSE(AlignWarped(camera, far, region, phone, 8.0, 50));
}

// The phone's view of the region is the camera's under a perspective warp (corners 2-7.5 px
// from the start), at half the contrast and brighter: the alignment is sub-pixel regardless,
// for a region aligned at full resolution and for one shrunk to 320 px across (with each
// axis's own scale: one scale for both put the shrunk region's far corners 0.7 px off).
TEST(AlignWarped, RecoversAPerspectiveWarpAtAnotherContrast) {
  cv::Mat camera(720, 1280, CV_8UC1);
  cv::RNG(8).fill(camera, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(camera, camera, cv::Size(0, 0), 2.5);
  const cv::Mat truth =
      (cv::Mat_<double>(3, 3) << 1.003, 0.004, 1.2, -0.003, 0.998, -1.4, 2e-6, -1.5e-6, 1);
  cv::Mat phone;
  cv::warpPerspective(camera, phone, truth, camera.size(), cv::INTER_CUBIC);
  phone.convertTo(phone, CV_8U, 0.5, 70);
  for (const std::vector<cv::Point2f>& region :
       {std::vector<cv::Point2f>{{420, 250}, {700, 240}, {710, 430}, {430, 440}},
        std::vector<cv::Point2f>{{300, 200}, {820, 210}, {800, 520}, {320, 530}}}) {
    double start = 0.0;
    for (const auto& q : region) {
      std::vector<cv::Point2f> in{q}, want;
      cv::perspectiveTransform(in, want, truth);
      start = std::max(start, static_cast<double>(cv::norm(want[0] - q)));
    }
    ASSERT_GT(start, 2.0);
    ASSERT_LT(start, 7.5);
    const auto h = AlignWarped(camera, cv::Mat::eye(3, 3, CV_64F), region, phone, 8.0, 20);
    ASSERT_TRUE(h) << "region from " << region[0];
    for (const auto& q : region) {
      std::vector<cv::Point2f> in{q}, got, want;
      cv::perspectiveTransform(in, got, *h);
      cv::perspectiveTransform(in, want, truth);
      EXPECT_LT(cv::norm(got[0] - want[0]), 0.15)
          << "corner " << q << ", " << start << " px off at the start";
    }
  }
  // A flat phone frame gives nothing to align to.
  const cv::Mat flat(camera.size(), CV_8UC1, cv::Scalar(128));
  EXPECT_FALSE(AlignWarped(camera, cv::Mat::eye(3, 3, CV_64F),
                           {{420, 250}, {700, 240}, {710, 430}, {430, 440}}, flat, 8.0, 20));
}

TEST(WarpedNcc, TellsTheSameViewFromAnother) {
  cv::Mat camera(480, 640, CV_8UC1), other(480, 640, CV_8UC1);
  cv::RNG(6).fill(camera, cv::RNG::UNIFORM, 0, 255);
  cv::RNG(7).fill(other, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(camera, camera, cv::Size(0, 0), 3.0);
  cv::GaussianBlur(other, other, cv::Size(0, 0), 3.0);
  const std::vector<cv::Point2f> region{{100, 100}, {300, 100}, {300, 250}, {100, 250}};
  const cv::Mat id = cv::Mat::eye(3, 3, CV_64F);
  EXPECT_GT(WarpedNcc(camera, id, region, camera), 0.99);
  EXPECT_LT(WarpedNcc(camera, id, region, other), 0.3);
  const std::vector<cv::Point2f> outside{{-500, -500}, {-400, -500}, {-400, -400}};
  EXPECT_EQ(WarpedNcc(camera, id, outside, camera), -1);
}

TEST(LocateOptions, ChecksNamesTheBadField) {
  LocateOptions o;
  EXPECT_FALSE(o.Check());
  o.isat.max_phone_height_m = 0.1;
  ASSERT_TRUE(o.Check());
  EXPECT_NE(o.Check()->find("min_phone_height_m"), std::string::npos);
  o = LocateOptions();
  o.refine.gravity_sigma_deg = 0;
  EXPECT_NE(o.Check()->find("refine: gravity_sigma_deg"), std::string::npos);
}

}  // namespace
}  // namespace camnav

namespace camnav {
namespace {

// An exact scene: a camera at 3.5 m pitched down, a POI at 2.4 m, a phone elsewhere; the iSAT
// chain must put the phone back to 1e-6 from exact rays and the exact relative pose.
struct IsatScene {
  Eigen::Vector3d camera{12, 20, 3.5}, poi{18, 27.95, 2.4}, phone{16.7, 23.1, 1.4};
  Eigen::Matrix3d camera_r = CamFromFloorRotation(56.3, 10, 0);
  Eigen::Matrix3d phone_r;
  Eigen::Matrix3d cam_from_phone_r;
  Eigen::Vector3d cam_from_phone_t;
  Eigen::Vector3d x1, x2;

  IsatScene(double pitch, double roll) : phone_r(CamFromFloorRotation(75, pitch, roll)) {
    cam_from_phone_r = camera_r * phone_r.transpose();
    const Eigen::Vector3d t = camera_r * (phone - camera);  // O_c in the camera's frame
    cam_from_phone_t = t.normalized();
    const Eigen::Vector3d in_phone = phone_r * (poi - phone);
    const Eigen::Vector3d in_cam = camera_r * (poi - camera);
    x1 = in_phone / in_phone.z();
    x2 = in_cam / in_cam.z();
  }
};

TEST(IsatPlace, PlacesAnUprightPhoneExactly) {
  const IsatScene s(0.0, 0.0);
  const IsatSolution p = IsatPlace(s.cam_from_phone_r, s.cam_from_phone_t, s.x1, s.x2, s.camera,
                                   s.poi, Eigen::Matrix3d::Identity());
  ASSERT_TRUE(p.ok) << p.message;
  EXPECT_NEAR((p.position_in_floor - s.phone).norm(), 0.0, 1e-6);
  EXPECT_NEAR(std::remainder(p.heading_rad * 180 / M_PI - 75.0, 360.0), 0.0, 1e-6);
  // r converts the unit-length relative pose to metres: |O_c O_s| = r.
  EXPECT_NEAR(p.scale, (s.phone - s.camera).norm(), 1e-6);
}

TEST(IsatPlace, GravityRemovesTheUprightAssumption) {
  const IsatScene s(-12.0, 3.0);
  const IsatSolution upright = IsatPlace(s.cam_from_phone_r, s.cam_from_phone_t, s.x1, s.x2,
                                         s.camera, s.poi, Eigen::Matrix3d::Identity());
  const Eigen::Vector3d gravity = s.phone_r * Eigen::Vector3d(0, 0, -9.81);
  const IsatSolution levelled = IsatPlace(s.cam_from_phone_r, s.cam_from_phone_t, s.x1, s.x2,
                                          s.camera, s.poi, LevelFromPhone(gravity));
  ASSERT_TRUE(upright.ok && levelled.ok);
  EXPECT_NEAR((levelled.position_in_floor - s.phone).norm(), 0.0, 1e-6);
  EXPECT_GT((upright.position_in_floor - s.phone).norm(), 0.1);  // the paper's assumption costs
}

TEST(IsatPlace, RefusesAPoiBehindACamera) {
  const IsatScene s(0.0, 0.0);
  const IsatSolution p = IsatPlace(s.cam_from_phone_r, s.cam_from_phone_t, -s.x1, s.x2, s.camera,
                                   s.poi, Eigen::Matrix3d::Identity());
  EXPECT_FALSE(p.ok);
  EXPECT_EQ(p.failure, "WEAK_GEOMETRY");
}

TEST(Locate, RefusalsAreValuesWithTheirCodes) {
  BuildingData data;
  data.id = "empty";
  data.floors.push_back({});
  const Building b(data);
  const cv::Mat phone_image(720, 1280, CV_8UC1, cv::Scalar(128));
  const Features none;
  const Intrinsics k = Intrinsics::FromFieldOfView(1280, 720, 65);
  LocateOptions options;
  for (LocateMethod m : {LocateMethod::kAnchor, LocateMethod::kIsat, LocateMethod::kAuto}) {
    const Fix f = Locate(b, phone_image, none, k, FrameRefs{}, std::nullopt, m, options);
    EXPECT_FALSE(f.ok);
    EXPECT_EQ(f.failure, "NO_POI_MATCH") << LocateMethodName(m);
    const Fix g =
        Locate(b, phone_image, none, k, FrameRefs{}, Eigen::Vector3d(0, 0, 0), m, options);
    EXPECT_EQ(g.failure, "BAD_INPUT");
  }
  options.min_inliers = 2;
  EXPECT_EQ(LocateAnchor(b, phone_image, none, k, {}, std::nullopt, options).failure, "BAD_INPUT");
  EXPECT_EQ(LocateIsat(b, phone_image, none, k, {}, std::nullopt, options).failure, "BAD_INPUT");
  EXPECT_FALSE(ParseLocateMethod("magic"));
}

}  // namespace
}  // namespace camnav

namespace camnav {
namespace {

TEST(MatchFeatures, FeaturesOfDifferentKindsNeverMatch) {
  cv::Mat image(480, 640, CV_8UC1);
  cv::RNG(9).fill(image, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.5);
  FeatureOptions brisk, orb;
  orb.type = FeatureType::kOrb;
  const Features a = ExtractFeatures(image, brisk), b = ExtractFeatures(image, orb);
  ASSERT_GT(a.size(), 10u);
  ASSERT_GT(b.size(), 10u);
  EXPECT_FALSE(MatchFeatures(a, a, MatchOptions()).empty());  // the same kind does
  EXPECT_TRUE(MatchFeatures(a, b, MatchOptions()).empty());   // 64- against 32-byte descriptors
}

// A low-contrast frame (a plain wall, blurred): BRISK at its threshold finds few corners; with
// min_features it looks again at lower thresholds, and the settings are checked.
TEST(ExtractFeatures, MinFeaturesLowersTheThresholdOnALowContrastFrame) {
  cv::Mat image(480, 640, CV_8UC1);
  cv::RNG(4).fill(image, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.2);
  image = image * 0.3 + 90;  // contrast cut to a third
  FeatureOptions plain;
  const size_t few = ExtractFeatures(image, plain).size();
  FeatureOptions more = plain;
  more.min_features = 400;
  const Features many = ExtractFeatures(image, more);
  EXPECT_LT(few, 400u);
  EXPECT_GE(many.size(), 400u);
  EXPECT_EQ(many.descriptors.rows, static_cast<int>(many.size()));
  EXPECT_EQ(ExtractFeatures(image, plain).size(), few);  // the threshold is set back
  more.brisk_min_threshold = 30;
  ASSERT_TRUE(more.Check().has_value());
  EXPECT_NE(more.Check()->find("brisk_min_threshold"), std::string::npos);
  more.brisk_min_threshold = 5;
  more.min_features = -1;
  EXPECT_TRUE(more.Check().has_value());
}

}  // namespace
}  // namespace camnav

namespace camnav {
namespace {

// Every match piled on one 3-D point (a POI anchor that repeats itself): OpenCV's SQPnP
// asserts on such a sample. The fix is refused as a value; nothing is thrown.
TEST(LocateAnchor, ADegenerateSetOfAnchorPointsIsRefusedNotThrown) {
  cv::Mat image(480, 640, CV_8UC1);
  cv::randu(image, 0, 255);
  cv::GaussianBlur(image, image, {5, 5}, 1.5);
  FeatureOptions fo;
  const Features phone = ExtractFeatures(image, fo);
  ASSERT_GT(phone.keypoints.size(), 50u);
  PoiAnchors anchors;
  anchors.features = phone;
  anchors.points_in_floor.assign(phone.keypoints.size(), Eigen::Vector3d(5.0, 3.0, 1.5));
  anchors.frame = image;
  Intrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 520;
  k.cx = 320;
  k.cy = 240;
  BuildingData data;
  data.floors.push_back({});
  data.floors[0].id = "F";
  Camera cam;
  cam.id = "c";
  data.cameras.push_back(cam);
  Poi poi;
  poi.id = "p";
  data.pois.push_back(poi);
  const Building b(std::move(data));
  Fix fix;
  EXPECT_NO_THROW(fix = LocateAnchor(b, image, phone, k, {anchors}, std::nullopt, LocateOptions{}));
  EXPECT_FALSE(fix.ok);
  EXPECT_FALSE(fix.failure.empty());
}

}  // namespace
}  // namespace camnav
