#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/geometry/camera.h"
#include "core/geometry/median.h"
#include "core/geometry/polygon.h"
#include "core/geometry/rigid3.h"

namespace camnav {
namespace {

TEST(CamFromFloorRotation, YawZeroPitchZeroLooksEastLevel) {
  const Eigen::Matrix3d r = CamFromFloorRotation(0, 0, 0);
  // Rows r, d, f: right is south, down is -z, forward is east.
  EXPECT_TRUE(r.row(0).isApprox(Eigen::RowVector3d(0, -1, 0)));
  EXPECT_TRUE(r.row(1).isApprox(Eigen::RowVector3d(0, 0, -1)));
  EXPECT_TRUE(r.row(2).isApprox(Eigen::RowVector3d(1, 0, 0)));
  EXPECT_TRUE(IsRotationMatrix(r));
}

TEST(CamFromFloorRotation, YawIsCounterClockwiseAndPitchLooksDown) {
  // Yaw 90 faces north.
  const Eigen::Matrix3d north = CamFromFloorRotation(90, 0, 0);
  EXPECT_TRUE(north.row(2).isApprox(Eigen::RowVector3d(0, 1, 0), 1e-12));
  // A point ahead and below the camera is on the optical axis when pitch is 45.
  const Eigen::Matrix3d down = CamFromFloorRotation(0, 45, 0);
  const Eigen::Vector3d in_cam = down * Eigen::Vector3d(1, 0, -1).normalized();
  EXPECT_NEAR(in_cam.x(), 0, 1e-12);
  EXPECT_NEAR(in_cam.y(), 0, 1e-12);
  EXPECT_NEAR(in_cam.z(), 1, 1e-12);
}

TEST(CamFromFloorRotation, PositiveRollTurnsImageContentClockwise) {
  Intrinsics k = Intrinsics::FromFieldOfView(640, 480, 90);
  const Rigid3d level = CamFromFloor(CamFromFloorRotation(0, 0, 0), Eigen::Vector3d::Zero());
  const Rigid3d rolled = CamFromFloor(CamFromFloorRotation(0, 0, 30), Eigen::Vector3d::Zero());
  // A point up and ahead: in the level image it is above the centre.
  const Eigen::Vector3d point(5, 0, 1);
  const auto a = ProjectToPixel(k, level * point);
  const auto b = ProjectToPixel(k, rolled * point);
  ASSERT_TRUE(a && b);
  EXPECT_NEAR(a->x(), 320, 1e-9);
  EXPECT_LT(a->y(), 240);
  // Clockwise on screen (y down): a point above the centre moves to the right.
  EXPECT_GT(b->x(), 320);
  EXPECT_NEAR((*b - Eigen::Vector2d(320, 240)).norm(), (*a - Eigen::Vector2d(320, 240)).norm(),
              1e-9);
}

TEST(Median, TheMiddleValueTheUpperOfTwoAndNaNOfNone) {
  EXPECT_EQ(Median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(Median({4.0, 1.0, 3.0, 2.0}), 3.0);
  EXPECT_EQ(Median({5.0}), 5.0);
  EXPECT_TRUE(std::isnan(Median({})));
}

TEST(Rigid3d, InverseComposesToIdentity) {
  const Rigid3d t{Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
                  Eigen::Vector3d(1, -2, 0.5)};
  const Rigid3d id = t * t.Inverse();
  EXPECT_TRUE(id.rotation.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_LT(id.translation.norm(), 1e-12);
  const Eigen::Vector3d p(3, 4, 5);
  EXPECT_TRUE((t.Inverse() * (t * p)).isApprox(p, 1e-12));
}

TEST(Rotation, NearestRotationRepairsSmallErrors) {
  Eigen::Matrix3d m = CamFromFloorRotation(30, 20, 10);
  m(0, 0) += 1e-4;
  EXPECT_TRUE(IsRotationMatrix(m, 1e-3));
  EXPECT_TRUE(IsRotationMatrix(NearestRotation(m), 1e-12));
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1;
  EXPECT_FALSE(IsRotationMatrix(reflection));
}

TEST(Intrinsics, CheckAndProjection) {
  Intrinsics k = Intrinsics::FromFieldOfView(1280, 720, 70);
  EXPECT_FALSE(k.Check());
  const auto centre = ProjectToPixel(k, {0, 0, 4});
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), 640, 1e-12);
  EXPECT_NEAR(centre->y(), 360, 1e-12);
  EXPECT_FALSE(ProjectToPixel(k, {0, 0, -1}));
  // The image edge is at half the field of view.
  const auto edge = ProjectToPixel(k, {std::tan(35 * M_PI / 180), 0, 1});
  EXPECT_NEAR(edge->x(), 1280, 1e-9);
  k.fx = 0;
  ASSERT_TRUE(k.Check());
  EXPECT_NE(k.Check()->find("fx"), std::string::npos);
}

TEST(Intrinsics, RadialDistortionPushesPointsOutward) {
  Intrinsics k = Intrinsics::FromFieldOfView(640, 480, 60);
  const auto plain = ProjectToPixel(k, {0.3, 0.2, 1});
  k.distortion = {0.1, 0, 0, 0, 0};
  const auto barrel = ProjectToPixel(k, {0.3, 0.2, 1});
  EXPECT_GT((*barrel - Eigen::Vector2d(320, 240)).norm(),
            (*plain - Eigen::Vector2d(320, 240)).norm());
}

TEST(Polygon, SimpleAndNotSimple) {
  const Polygon2d square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_FALSE(CheckSimplePolygon(square));
  EXPECT_DOUBLE_EQ(SignedArea(square), 1.0);
  const Polygon2d bowtie{{0, 0}, {1, 1}, {1, 0}, {0, 1}};
  ASSERT_TRUE(CheckSimplePolygon(bowtie));
  EXPECT_NE(CheckSimplePolygon(bowtie)->find("cross"), std::string::npos);
  EXPECT_TRUE(CheckSimplePolygon({{0, 0}, {1, 0}, {2, 0}}));          // zero area
  EXPECT_TRUE(CheckSimplePolygon({{0, 0}, {1, 0}}));                  // too few
  EXPECT_TRUE(CheckSimplePolygon({{0, 0}, {1, 0}, {1, 0}, {0, 1}}));  // repeated vertex
  // A spike that folds back along its neighbour.
  EXPECT_TRUE(CheckSimplePolygon({{0, 0}, {2, 0}, {1, 0}, {1, 1}}));
  // Concave but simple.
  EXPECT_FALSE(CheckSimplePolygon({{0, 0}, {4, 0}, {4, 4}, {2, 1}, {0, 4}}));
  // Touching itself at a vertex is not simple.
  EXPECT_TRUE(CheckSimplePolygon({{0, 0}, {4, 0}, {2, 2}, {4, 4}, {0, 4}, {2, 2}}));
}

TEST(Polygon, ContainsAndDistances) {
  const Polygon2d l_shape{{0, 0}, {4, 0}, {4, 1}, {1, 1}, {1, 4}, {0, 4}};
  EXPECT_TRUE(PolygonContains(l_shape, {0.5, 3}));
  EXPECT_TRUE(PolygonContains(l_shape, {3, 0.5}));
  EXPECT_FALSE(PolygonContains(l_shape, {3, 3}));
  EXPECT_TRUE(PolygonContains(l_shape, {4, 0.5}));               // boundary
  EXPECT_NEAR(DistanceToBoundary(l_shape, {3, 3}), 2.0, 1e-12);  // to the edge y = 1
  EXPECT_NEAR(DistanceToSegment({0, 0}, {10, 0}, {5, 3}), 3.0, 1e-12);
  EXPECT_NEAR(DistanceToSegment({0, 0}, {10, 0}, {13, 4}), 5.0, 1e-12);
}

}  // namespace
}  // namespace camnav
