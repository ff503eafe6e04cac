// The semantic map's labels on the demo building (corridor y 5..8 with doors at x 13.5..14.5,
// rooms north and south of it).
#include "core/semantic/semantic_map.h"

#include <limits>

#include <gtest/gtest.h>

#include "config/building_loader.h"
#include "tests/config/test_support.h"

namespace camnav {
namespace {

class SemanticMapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto loaded =
        config::LoadBuildingFile(testing::SourcePath("floorplans/demo/building.json"));
    ASSERT_TRUE(loaded.ok());
    b_ = loaded.building;
  }
  std::string Label(const Eigen::Vector3d& p, const Eigen::Vector3d& from) const {
    const auto area = LabelPoint(*b_, 0, p, from, 0.10);
    return area ? b_->areas()[*area].id : "(none)";
  }
  std::shared_ptr<const Building> b_;
};

TEST_F(SemanticMapTest, LabelsByTheAreaUnderThePointOnTheSideItWasSeenFrom) {
  const Eigen::Vector3d corridor(20, 6.5, 1.5);
  EXPECT_EQ(Label({22, 6.0, 0.0}, corridor), "corridor");       // on the corridor's floor
  EXPECT_EQ(Label({5, 10, 2.9}, {5, 7, 1.5}), "lobby");         // on the lobby's ceiling
  EXPECT_EQ(Label({19, 8.0, 2.0}, corridor), "corridor");       // on the corridor's wall
  EXPECT_EQ(Label({19, 8.0, 2.0}, {19, 11, 1.5}), "room-202");  // the same wall, from inside
  // Put 0.4 m behind the wall by its triangulation: no camera sees through a wall.
  EXPECT_EQ(Label({19, 8.4, 2.0}, corridor), "corridor");
  EXPECT_EQ(Label({30, 4.6, 2.0}, {30, 6.5, 1.5}), "corridor");
  // Seen through the open door of room 201 (x 13.5..14.5 at y 8): in the room.
  EXPECT_EQ(Label({14, 12, 1.0}, {14, 6.5, 1.5}), "room-201");
  // Beyond the outer wall: back on it, inside.
  EXPECT_EQ(Label({33, 6.5, 1.5}, corridor), "corridor");
}

TEST_F(SemanticMapTest, KeepsPointsByIdCountsThemAndIsBounded) {
  SemanticMapOptions options;
  options.max_points = 3;
  SemanticMap map(*b_, options);
  const Eigen::Vector3d corridor(20, 6.5, 1.5);
  EXPECT_TRUE(map.Upsert(1, {0, {22, 6, 0}, corridor, std::nullopt, 0.5, {10, 20}}));
  EXPECT_TRUE(map.Upsert(2, {0, {19, 8, 2}, corridor, std::nullopt, 0.5, {10, 20}}));
  EXPECT_TRUE(map.Upsert(3, {0, {5, 10, 2.9}, {5, 7, 1.5}, std::nullopt, 0.5, {10, 20}}));
  EXPECT_FALSE(map.Upsert(4, {0, {23, 6, 0}, corridor, std::nullopt, 0.5, {10, 20}}));
  EXPECT_EQ(map.refused(), 1u);
  // A refined point moves and is labelled again, also when the map is full.
  EXPECT_TRUE(map.Upsert(3, {0, {21, 6, 0}, corridor, std::nullopt, 0.5, {10, 20}}));
  const auto counts = map.Counts(0);
  ASSERT_EQ(counts.size(), 1u);
  EXPECT_EQ(b_->areas()[*counts[0].area].id, "corridor");
  EXPECT_EQ(counts[0].points, 3u);
  // A point 12 m from the camera that made it is left out, and a kept one that a refinement
  // moves beyond max_range_m goes.
  EXPECT_FALSE(map.Upsert(5, {0, {32, 6.5, 1.5}, corridor, std::nullopt, 0.5, {10, 20}}));
  EXPECT_EQ(map.points().size(), 3u);
  EXPECT_FALSE(map.Upsert(1, {0, {31, 6.5, 1.5}, corridor, std::nullopt, 0.5, {10, 20}}));
  EXPECT_EQ(map.points().size(), 2u);
  EXPECT_EQ(map.refused(), 1u);  // only the full map's refusal counts as one
  SemanticMapOptions bad;
  bad.max_depth_sigma_m = 0.0;
  EXPECT_TRUE(bad.Check().has_value());
  bad = SemanticMapOptions();
  bad.max_seen_from_sigma_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(bad.Check(), "max_seen_from_sigma_m must be > 0");
  bad = SemanticMapOptions();
  bad.max_range_m = 0.0;
  EXPECT_TRUE(bad.Check().has_value());
  bad = SemanticMapOptions();
  bad.view_side_m = -1.0;
  EXPECT_TRUE(bad.Check());
  bad = {};
  bad.max_points = 0;
  EXPECT_TRUE(bad.Check());
  EXPECT_FALSE(SemanticMapOptions{}.Check());
}

// A point's uncertainty `sigma` (a member of SemanticPoint) just under `bound` is kept, as one
// not known (0); just over it, infinite (seen along one ray only) or NaN, it is left out, and a
// kept point that a later update takes beyond it goes. Adds points 1 to 5 to `map`, keeping 2.
void ExpectBound(SemanticMap& map, double SemanticPoint::*sigma, double bound) {
  SemanticPoint p{0, {22, 6, 0}, {20, 6.5, 1.5}, std::nullopt, 0.5, {10, 20}};
  p.*sigma = bound * 0.9;
  EXPECT_TRUE(map.Upsert(1, p));
  p.*sigma = 0.0;  // not known: as the points read back from a store
  EXPECT_TRUE(map.Upsert(2, p));
  p.*sigma = bound * 1.1;
  EXPECT_FALSE(map.Upsert(3, p));
  p.*sigma = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(map.Upsert(4, p));
  p.*sigma = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(map.Upsert(5, p));
  EXPECT_EQ(map.points().size(), 2u);
  p.*sigma = bound * 2.0;
  EXPECT_FALSE(map.Upsert(1, p));
  EXPECT_EQ(map.points().size(), 1u);
  EXPECT_EQ(map.refused(), 0u);
}

TEST_F(SemanticMapTest, LeavesOutPointsWhoseDepthIsNotKnownWell) {
  SemanticMap map(*b_);
  ExpectBound(map, &SemanticPoint::depth_sigma_m, SemanticMapOptions{}.max_depth_sigma_m);
}

TEST_F(SemanticMapTest, LeavesOutPointsMadeWhereTheTrackWasUncertain) {
  SemanticMap map(*b_);
  ExpectBound(map, &SemanticPoint::seen_from_sigma_m, SemanticMapOptions{}.max_seen_from_sigma_m);
  SemanticMapOptions loose;
  loose.max_seen_from_sigma_m = 2.0;
  SemanticMap kept(*b_, loose);
  SemanticPoint p{0, {22, 6, 0}, {20, 6.5, 1.5}, std::nullopt, 0.5, {10, 20}};
  p.seen_from_sigma_m = 1.5;
  EXPECT_TRUE(kept.Upsert(1, p));
}

TEST_F(SemanticMapTest, LeavesOutPointsWhoseCameraTheMapMovedFar) {
  SemanticMap map(*b_);
  ExpectBound(map, &SemanticPoint::seen_from_shift_m, SemanticMapOptions{}.max_seen_from_shift_m);
  SemanticMapOptions bad;
  bad.max_seen_from_shift_m = 0.0;
  EXPECT_EQ(bad.Check(), "max_seen_from_shift_m must be > 0");
  bad.max_seen_from_shift_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(bad.Check(), "max_seen_from_shift_m must be > 0");
}

}  // namespace
}  // namespace camnav
