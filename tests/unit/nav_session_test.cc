// The navigation session's states, destinations and refusals, and the plausibility check of
// fixes, on the demo building.
#include <gtest/gtest.h>

#include "config/building_loader.h"
#include "core/nav/session.h"
#include "tests/config/test_support.h"

namespace camnav {
namespace {

std::shared_ptr<const Building> Demo() {
  const auto loaded =
      config::LoadBuildingFile(testing::SourcePath("floorplans/demo/building.json"));
  EXPECT_TRUE(loaded.ok());
  return loaded.building;
}

Session DemoSession(const std::shared_ptr<const Building>& b) {
  return Session(b, std::make_shared<const RouteGraph>(*b),
                 Intrinsics::FromFieldOfView(640, 480, 65), SessionOptions{});
}

TEST(NavSession, LocatingWithoutCamerasAndNeverAGuess) {
  const auto b = Demo();
  Session s = DemoSession(b);
  ASSERT_FALSE(s.SetDestination("Room 209"));
  const PhoneFrame frame{0.0, cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)), std::nullopt,
                         std::nullopt, std::nullopt};
  for (int i = 0; i < 3; ++i) {
    const NavUpdate u = s.Process(frame, {});
    EXPECT_EQ(u.frame, i);
    EXPECT_EQ(u.state, NavState::kLocating);
    EXPECT_FALSE(u.position);
    EXPECT_FALSE(u.fix);       // nothing to locate against
    EXPECT_FALSE(u.guidance);  // no position, no instruction
  }
}

TEST(NavSession, RefusesAFrameOfTheWrongSizeAndGoesOn) {
  const auto b = Demo();
  Session s = DemoSession(b);
  CameraFrameFeatures camera;
  const PhoneFrame wrong{0.0, cv::Mat(240, 320, CV_8UC1, cv::Scalar(0)), std::nullopt, std::nullopt,
                         std::nullopt};
  const NavUpdate u = s.Process(wrong, {&camera});
  ASSERT_TRUE(u.fix);
  EXPECT_EQ(u.fix->failure, "BAD_INPUT");
  EXPECT_NE(u.fix->message.find("320x240"), std::string::npos) << u.fix->message;
  const PhoneFrame right{0.1, cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), std::nullopt, std::nullopt,
                         std::nullopt};
  const NavUpdate v = s.Process(right, {&camera});
  ASSERT_TRUE(v.fix);
  EXPECT_EQ(v.fix->failure, "NO_POI_MATCH");
  EXPECT_EQ(v.frame, 1);
}

TEST(NavSession, DestinationsByNameWithSuggestions) {
  const auto b = Demo();
  Session s = DemoSession(b);
  EXPECT_FALSE(s.SetDestination("kitchen"));
  const auto kitchen = s.destination();
  ASSERT_TRUE(kitchen);
  const auto error = s.SetDestination("Kitchenette on the moon");
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("did you mean"), std::string::npos) << *error;
  EXPECT_EQ(s.destination(), kitchen);  // the previous one is kept
}

TEST(NavSession, OptionsAreChecked) {
  SessionOptions o;
  EXPECT_FALSE(o.Check());
  o.hold_s = -1;
  EXPECT_TRUE(o.Check());
  o = SessionOptions{};
  o.guidance.arrive_m = 0;
  EXPECT_TRUE(o.Check());
  o = SessionOptions{};
  o.odometry_min_features = -1;
  ASSERT_TRUE(o.Check());
  EXPECT_EQ(*o.Check(), "odometry_min_features must be >= 0");
  o = SessionOptions{};
  o.locate_interval_s = -0.1;
  ASSERT_TRUE(o.Check());
  EXPECT_EQ(*o.Check(), "locate_interval_s must be >= 0");
  o = SessionOptions{};
  o.poi_view_margin = -1;
  ASSERT_TRUE(o.Check());
  EXPECT_EQ(*o.Check(), "poi_view_margin must be in [0, 10]");
  o = SessionOptions{};
  o.poi_view_range_m = 0;
  ASSERT_TRUE(o.Check());
  EXPECT_EQ(*o.Check(), "poi_view_range_m must be > 0");
  o = SessionOptions{};
  o.steps_pull_per_s = 0;
  ASSERT_TRUE(o.Check());
  EXPECT_EQ(*o.Check(), "steps_pull_per_s must be > 0");
  o = SessionOptions{};
  o.steps_jump_sigmas = 0.5;  // not beyond the band that is left alone (1 sigma)
  ASSERT_TRUE(o.Check());
  EXPECT_EQ(*o.Check(), "steps_jump_sigmas must be 0 or more than steps_within_sigmas");
  o.steps_jump_sigmas = 0;  // never
  EXPECT_FALSE(o.Check());
  o.steps_max_sigma_m = -1;
  ASSERT_TRUE(o.Check());
  EXPECT_EQ(*o.Check(), "steps_max_sigma_m must be >= 0");
  o = SessionOptions{};
  o.steps.default_step_m = 5.0;
  ASSERT_TRUE(o.Check());
  EXPECT_EQ(o.Check()->rfind("steps: ", 0), 0u);
}

// While tracking, a frame is located only against the cameras whose POIs the phone may see.
TEST(NavSession, CamerasWithPoisInViewOfThePhone) {
  const auto b = Demo();
  const Intrinsics k = Intrinsics::FromFieldOfView(640, 480, 65);
  const size_t lobby = *b->FindCamera("cam-lobby");
  const auto sees = [&](double x, double y, double yaw_deg, double range_m = 25.0) -> bool {
    const Rigid3d phone = CamFromFloor(CamFromFloorRotation(yaw_deg, 0, 0), {x, y, 1.5});
    return CamerasWithPoisInView(*b, k, 0, phone, 0.25, range_m).at(lobby);
  };
  EXPECT_TRUE(sees(5.0, 8.0, 90.0));        // facing the reception sign from 6 m
  EXPECT_TRUE(sees(5.0, 8.0, 130.0));       // the sign just outside the image: within the margin
  EXPECT_FALSE(sees(5.0, 8.0, -90.0));      // back to it (and to the poster)
  EXPECT_FALSE(sees(5.0, 8.0, 90.0, 3.0));  // farther than the range
  EXPECT_FALSE(sees(5.0, 15.0, -90.0));     // behind the sign's wall, facing its back
  // The corridor's camera sees no POI in that view.
  const Rigid3d facing_sign = CamFromFloor(CamFromFloorRotation(90, 0, 0), {5.0, 8.0, 1.5});
  EXPECT_FALSE(CamerasWithPoisInView(*b, k, 0, facing_sign, 0.25, 25.0)
                   .at(*b->FindCamera("cam-corridor-west")));
}

// The map's own pose lets the next frame skip the cameras with no POI in view; anything less
// (a fix that disagreed, a bridged or relocalized frame, too few points) has it try every camera.
TEST(NavSession, OnlyAFrameTheMapPlacedSkipsCameras) {
  TrackResult tracked;
  tracked.ok = true;
  tracked.source = PoseSource::kTracked;
  tracked.tracked = 40;
  EXPECT_TRUE(MapTracked(tracked, 15, true));
  EXPECT_FALSE(MapTracked(tracked, 15, false));  // no map (a fix alone placed it)
  EXPECT_FALSE(MapTracked(tracked, 41, true));
  TrackResult r = tracked;
  r.fix_disagreed = true;  // the second disagreeing fix must come at once
  EXPECT_FALSE(MapTracked(r, 15, true));
  r = tracked;
  r.bridged = true;
  EXPECT_FALSE(MapTracked(r, 15, true));
  r = tracked;
  r.source = PoseSource::kRelocalized;
  EXPECT_FALSE(MapTracked(r, 15, true));
  r = tracked;
  r.ok = false;
  EXPECT_FALSE(MapTracked(r, 15, true));
}

TEST(Implausible, OutsideTheFloorOrBehindAWall) {
  const auto b = Demo();
  Fix fix;
  fix.ok = true;
  fix.floor = 0;
  fix.poi = b->FindPoi("lobby-poster");
  ASSERT_TRUE(fix.poi);
  fix.position_in_floor = {3.0, 8.0, 1.5};  // in the lobby, in sight of the poster
  EXPECT_FALSE(Implausible(*b, fix));
  fix.position_in_floor = {1.2, 18.0, 1.5};  // the poster's mirror image, outside the building
  ASSERT_TRUE(Implausible(*b, fix));
  EXPECT_NE(Implausible(*b, fix)->find("outside floor"), std::string::npos);
  fix.position_in_floor = {12.0, 11.0, 1.5};  // in room 201, behind the lobby's wall
  ASSERT_TRUE(Implausible(*b, fix));
  EXPECT_NE(Implausible(*b, fix)->find("behind a wall from lobby-poster"), std::string::npos);
}

}  // namespace
}  // namespace camnav
