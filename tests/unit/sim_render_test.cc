// The renderer is exact: known 3-D points land on their projected pixels, nearer surfaces hide
// farther ones, and the same seed gives the same frame.
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/sim/motion.h"
#include "core/sim/nuisance.h"
#include "core/sim/render.h"
#include "core/sim/scene.h"

namespace camnav::sim {
namespace {

std::shared_ptr<const Texture> Flat(uint8_t b, uint8_t g, uint8_t r) {
  return std::make_shared<Texture>(cv::Mat(4, 4, CV_8UC3, cv::Scalar(b, g, r)));
}

// Intensity-weighted centroid of channel `c` in a window.
Eigen::Vector2d Centroid(const cv::Mat& linear, const Eigen::Vector2d& around, int radius) {
  double sum = 0, sx = 0, sy = 0;
  for (int y = static_cast<int>(around.y()) - radius; y <= static_cast<int>(around.y()) + radius;
       ++y) {
    for (int x = static_cast<int>(around.x()) - radius; x <= static_cast<int>(around.x()) + radius;
         ++x) {
      if (x < 0 || y < 0 || x >= linear.cols || y >= linear.rows) continue;
      const double v = linear.at<cv::Vec3f>(y, x)[1];
      sum += v;
      sx += v * x;
      sy += v * y;
    }
  }
  return sum > 0 ? Eigen::Vector2d(sx / sum, sy / sum) : Eigen::Vector2d(-1, -1);
}

void ExpectMarkersLandOnTheirPixels(const Intrinsics& k) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Rigid3d cam_from_floor =
      CamFromFloor(CamFromFloorRotation(25.0, 12.0, -4.0), Eigen::Vector3d(1.0, 2.0, 1.6));
  const Rigid3d floor_from_cam = cam_from_floor.Inverse();
  Scene scene;
  std::vector<Eigen::Vector3d> markers;
  for (int i = 0; i < 12; ++i) {
    // A point in front of the camera, well inside the image.
    const Eigen::Vector2d pixel(k.width * (0.1 + 0.8 * unit(rng)),
                                k.height * (0.1 + 0.8 * unit(rng)));
    const double depth = 2.0 + 8.0 * unit(rng);
    const Eigen::Vector3d in_cam = RayThroughPixel(k, pixel) * depth;
    const Eigen::Vector3d in_floor = floor_from_cam * in_cam;
    markers.push_back(in_floor);
    // A small fronto-parallel white square, about 5 px wide.
    const double size = 5.0 * depth / k.fx;
    Surface s = FacingRectangle(in_floor, -(floor_from_cam.rotation * in_cam.normalized()),
                                floor_from_cam.rotation * Eigen::Vector3d(0, -1, 0), size, size);
    s.texture = Flat(255, 255, 255);
    s.lit = false;
    scene.surfaces.push_back(s);
  }
  RenderOptions options;
  options.samples_per_axis = 4;
  const Rendering r = Render(scene, k, cam_from_floor, options);
  for (const auto& m : markers) {
    const auto expected = ProjectToPixel(k, cam_from_floor * m);
    ASSERT_TRUE(expected);
    const Eigen::Vector2d got = Centroid(r.linear, *expected, 6);
    EXPECT_LT((got - *expected).norm(), 0.5)
        << "expected " << expected->transpose() << " got " << got.transpose();
    // The depth map holds the camera z of the marker.
    const int x = static_cast<int>(std::lround(expected->x()));
    const int y = static_cast<int>(std::lround(expected->y()));
    EXPECT_NEAR(r.depth.at<float>(y, x), (cam_from_floor * m).z(), 1e-2);
  }
}

TEST(SimRender, KnownPointsLandOnTheirPixels) {
  ExpectMarkersLandOnTheirPixels(Intrinsics::FromFieldOfView(640, 480, 65));
}

TEST(SimRender, KnownPointsLandOnTheirPixelsWithDistortion) {
  Intrinsics k = Intrinsics::FromFieldOfView(640, 480, 70);
  k.cx = 325.5;
  k.cy = 236.0;
  k.distortion = {-0.12, 0.03, 0.001, -0.0005, 0.0};
  ExpectMarkersLandOnTheirPixels(k);
}

TEST(SimRender, NearerSurfacesHideFartherOnes) {
  const Intrinsics k = Intrinsics::FromFieldOfView(320, 240, 60);
  const Rigid3d cam_from_floor =
      CamFromFloor(CamFromFloorRotation(0, 0, 0), Eigen::Vector3d(0, 0, 1.5));
  Scene scene;
  // Far green wall at x = 6, near red panel at x = 3 covering the left half of the view.
  Surface far = FacingRectangle({6, 0, 1.5}, {-1, 0, 0}, {0, 0, 1}, 20, 10);
  far.texture = Flat(0, 255, 0);
  far.lit = false;
  Surface near = FacingRectangle({3, 2.5, 1.5}, {-1, 0, 0}, {0, 0, 1}, 5, 5);  // y from 0 to 5
  near.texture = Flat(0, 0, 255);
  near.lit = false;
  near.label = 3;
  // Listed far-last so the result cannot come from the order of the list.
  scene.surfaces = {near, far};
  const Rendering r = Render(scene, k, cam_from_floor);
  // North (+y) is to the camera's left: left half red (label 3), right half green.
  const cv::Vec3f left = r.linear.at<cv::Vec3f>(120, 40);
  const cv::Vec3f right = r.linear.at<cv::Vec3f>(120, 280);
  EXPECT_GT(left[2], 0.9f);
  EXPECT_LT(left[1], 0.1f);
  EXPECT_GT(right[1], 0.9f);
  EXPECT_LT(right[2], 0.1f);
  EXPECT_NEAR(r.depth.at<float>(120, 40), 3.0, 1e-4);
  EXPECT_NEAR(r.depth.at<float>(120, 280), 6.0, 1e-4);
  EXPECT_EQ(r.labels.at<uint16_t>(120, 40), 3);
  EXPECT_EQ(r.labels.at<uint16_t>(120, 280), 0);
  // The boundary lies where the panel's edge (y = 0) projects: the image centre column.
  for (int x = 150; x < 170; ++x) {
    const bool red = r.linear.at<cv::Vec3f>(120, x)[2] > 0.5f;
    EXPECT_EQ(red, x < 160) << x;
  }
}

TEST(SimRender, TransparentPartsOfCutOutsShowWhatIsBehind) {
  const Intrinsics k = Intrinsics::FromFieldOfView(200, 200, 60);
  const Rigid3d cam_from_floor =
      CamFromFloor(CamFromFloorRotation(0, 0, 0), Eigen::Vector3d(0, 0, 1.0));
  cv::Mat alpha = cv::Mat::zeros(10, 10, CV_8UC1);
  alpha(cv::Rect(0, 0, 5, 10)).setTo(255);  // left half opaque
  Surface cutout = FacingRectangle({3, 0, 1.0}, {-1, 0, 0}, {0, 0, 1}, 2, 2);
  cutout.texture =
      std::make_shared<Texture>(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0, 0, 255)), alpha);
  cutout.lit = false;
  cutout.label = 9;
  Surface wall = FacingRectangle({8, 0, 1.0}, {-1, 0, 0}, {0, 0, 1}, 30, 30);
  wall.texture = Flat(0, 255, 0);
  wall.lit = false;
  const Rendering r = Render(Scene{{cutout, wall}, {}, {}}, k, cam_from_floor);
  EXPECT_EQ(r.labels.at<uint16_t>(100, 80), 9);   // left of centre: opaque half
  EXPECT_EQ(r.labels.at<uint16_t>(100, 120), 0);  // right of centre: see-through
  EXPECT_GT(r.linear.at<cv::Vec3f>(100, 120)[1], 0.9f);
}

TEST(SimRender, SameSeedSameFrame) {
  const Intrinsics k = Intrinsics::FromFieldOfView(160, 120, 60);
  cv::Mat tex(64, 64, CV_8UC3);
  cv::randu(tex, 0, 255);
  Surface wall = FacingRectangle({4, 0, 1.5}, {-1, 0, 0}, {0, 0, 1}, 6, 4);
  wall.texture = std::make_shared<Texture>(tex);
  Scene scene{{wall}, {}, {}};
  scene.lighting.lights.push_back({Eigen::Vector3d(2, 0, 2.9), 0.6, 4.0});
  const Rigid3d pose = CamFromFloor(CamFromFloorRotation(3, 2, 1), Eigen::Vector3d(0, 0, 1.5));
  CameraResponse response;
  response.noise_sigma = 3.0;
  response.motion_blur_px = 4.0;
  const cv::Mat a = Develop(Render(scene, k, pose).linear, response, 42);
  const cv::Mat b = Develop(Render(scene, k, pose).linear, response, 42);
  const cv::Mat c = Develop(Render(scene, k, pose).linear, response, 43);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);
}

TEST(SimMotion, WalkFollowsWaypointsAndFacesAhead) {
  PhoneWalk walk;
  walk.waypoints = {{0, 0}, {10, 0}, {10, 5}};
  walk.shake_deg = 0.0;
  walk.bob_m = 0.0;
  walk.speed_mps = 1.0;
  walk.fps = 2.0;
  const auto poses = SamplePhoneWalk(walk, 1);
  ASSERT_EQ(poses.size(), 31u);  // 15 m at 1 m/s, 2 frames/s, both ends
  EXPECT_NEAR(poses[0].yaw_deg, 0.0, 1e-9);
  EXPECT_TRUE(poses[10].position_in_floor.isApprox(Eigen::Vector3d(5, 0, 1.45)));
  EXPECT_NEAR(poses[28].yaw_deg, 90.0, 1e-9);
  EXPECT_TRUE(poses.back().position_in_floor.head<2>().isApprox(Eigen::Vector2d(10, 5)));
  // Determinism with shake.
  walk.shake_deg = 1.0;
  const auto a = SamplePhoneWalk(walk, 5);
  const auto b = SamplePhoneWalk(walk, 5);
  EXPECT_EQ(a[7].roll_deg, b[7].roll_deg);
  EXPECT_NE(a[7].roll_deg, SamplePhoneWalk(walk, 6)[7].roll_deg);
  walk.waypoints = {{1, 1}};
  EXPECT_TRUE(walk.Check());
}

TEST(SimMotion, AWalkCanStartLookingAtASign) {
  PhoneWalk walk;
  walk.waypoints = {{0, 0}, {10, 0}};
  walk.shake_deg = 0.0;
  walk.bob_m = 0.0;
  walk.speed_mps = 1.0;
  walk.fps = 2.0;
  walk.look_first_at_in_floor = Eigen::Vector3d(0, -4, 1.45 + 4);  // behind-right, 45 deg up
  walk.look_first_s = 2.0;
  walk.look_turn_s = 1.0;
  const auto poses = SamplePhoneWalk(walk, 1);
  ASSERT_EQ(poses.size(), 27u);  // 3 s standing, then 10 m at 1 m/s, 2 frames/s, both ends
  EXPECT_NEAR(poses[0].yaw_deg, -90.0, 1e-9);
  EXPECT_NEAR(poses[0].pitch_deg, -45.0, 1e-9);  // looking up at it
  EXPECT_NEAR(poses[3].yaw_deg, -90.0, 1e-9);    // still at 1.5 s
  EXPECT_NEAR(poses[5].yaw_deg, -45.0, 1e-9);    // half way round at 2.5 s
  EXPECT_NEAR(poses[6].yaw_deg, 0.0, 1e-9);      // then the way ahead
  EXPECT_NEAR(poses[6].pitch_deg, walk.pitch_deg, 1e-9);
  for (int i = 0; i <= 6; ++i) EXPECT_EQ(poses[static_cast<size_t>(i)].distance_m, 0.0);
  EXPECT_TRUE(poses[8].position_in_floor.isApprox(Eigen::Vector3d(1, 0, 1.45)));
  walk.look_turn_s = 0.0;
  EXPECT_TRUE(walk.Check());
}

}  // namespace
}  // namespace camnav::sim
