#include "core/building/building.h"

#include <gtest/gtest.h>

#include "core/building/graph.h"

namespace camnav {
namespace {

TEST(ConnectedComponents, GroupsAndOrdersParts) {
  const auto parts = ConnectedComponents(6, {{0, 1}, {1, 2}, {4, 5}});
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_EQ(parts[0], (std::vector<size_t>{0, 1, 2}));
  EXPECT_EQ(parts[1], (std::vector<size_t>{4, 5}));
  EXPECT_EQ(parts[2], (std::vector<size_t>{3}));
  EXPECT_EQ(ConnectedComponents(0, {}).size(), 0u);
  EXPECT_EQ(ConnectedComponents(3, {{0, 1}, {1, 2}, {2, 0}}).size(), 1u);
  // Out-of-range edges are ignored rather than crashing.
  EXPECT_EQ(ConnectedComponents(2, {{0, 7}}).size(), 2u);
}

TEST(FloorImage, PixelAndFloorRoundTrip) {
  const FloorImage image{"plan.png", 25.0, {25.0, 375.0}};
  EXPECT_TRUE(image.PixelFromFloor({0, 0}).isApprox(Eigen::Vector2d(25, 375)));
  // North is up on the image.
  EXPECT_TRUE(image.PixelFromFloor({0, 14}).isApprox(Eigen::Vector2d(25, 25)));
  const Eigen::Vector2d p(12.3, 4.5);
  EXPECT_TRUE(image.FloorFromPixel(image.PixelFromFloor(p)).isApprox(p, 1e-12));
}

TEST(PoiPlane, CornersAreOrderedAsSeenFromTheFront) {
  // A sign on a north wall, facing south (normal -y).
  const PoiPlane plane{{0, -1, 0}, {0, 0, 1}, 2.0, 1.0};
  const auto c = plane.Corners({5, 10, 2});
  ASSERT_EQ(c.size(), 4u);
  // Seen from the south (looking north), "left" is west (-x).
  EXPECT_TRUE(c[0].isApprox(Eigen::Vector3d(4, 10, 2.5)));
  EXPECT_TRUE(c[1].isApprox(Eigen::Vector3d(6, 10, 2.5)));
  EXPECT_TRUE(c[2].isApprox(Eigen::Vector3d(6, 10, 1.5)));
  EXPECT_TRUE(c[3].isApprox(Eigen::Vector3d(4, 10, 1.5)));
}

TEST(Building, FindsByIdAndArea) {
  BuildingData data;
  data.id = "b";
  data.floors.push_back({"L1", "Ground", 0.0, 3.0, std::nullopt});
  data.areas.push_back({"a", "A", "room", 0, {{0, 0}, {2, 0}, {2, 2}, {0, 2}}});
  data.areas.push_back({"b", "B", "room", 0, {{2, 0}, {4, 0}, {4, 2}, {2, 2}}});
  data.landmarks.push_back({"x", "X", "door", 0, {1, 1}, 0});
  const Building b(std::move(data));
  EXPECT_EQ(b.FindFloor("L1"), 0u);
  EXPECT_EQ(b.FindFloor("L2"), std::nullopt);
  EXPECT_EQ(b.FindLandmark("x"), 0u);
  EXPECT_EQ(b.AreaAt(0, {3, 1}), 1u);
  EXPECT_EQ(b.AreaAt(0, {5, 1}), std::nullopt);
  EXPECT_EQ(b.AreaAt(1, {1, 1}), std::nullopt);
}

}  // namespace
}  // namespace camnav
