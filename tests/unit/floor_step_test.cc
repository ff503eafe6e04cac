// The step length from the floor under the phone, on synthetic scenes: a corridor's floor,
// walls and a table top seen from two poses of a phone 1.4 m above the floor.
#include "core/vo/floor_step.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

namespace camnav {
namespace {

const Intrinsics kPhone = Intrinsics::FromFieldOfView(640, 480, 65);

struct Views {
  std::vector<Eigen::Vector3d> before, now;
  Eigen::Matrix3d now_from_before;
  Eigen::Vector3d direction_in_now;
  Eigen::Vector3d down_in_before;
};

// Points seen from `a` and `b`, with pixel noise of `sigma_px`; the relative pose exact.
Views See(const std::vector<Eigen::Vector3d>& points, const Rigid3d& a, const Rigid3d& b,
          double sigma_px, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, sigma_px);
  Views v;
  const auto ray = [&](const Rigid3d& pose, const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = pose * p;
    const Eigen::Vector2d px(kPhone.fx * q.x() / q.z() + kPhone.cx + noise(rng),
                             kPhone.fy * q.y() / q.z() + kPhone.cy + noise(rng));
    return Eigen::Vector3d((px.x() - kPhone.cx) / kPhone.fx, (px.y() - kPhone.cy) / kPhone.fy, 1.0)
        .normalized();
  };
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d qa = a * p, qb = b * p;
    if (qa.z() < 0.3 || qb.z() < 0.3) continue;
    if (std::abs(qa.x() / qa.z()) > 0.6 || std::abs(qa.y() / qa.z()) > 0.45) continue;
    v.before.push_back(ray(a, p));
    v.now.push_back(ray(b, p));
  }
  const Rigid3d now_from_before = b * a.Inverse();
  v.now_from_before = now_from_before.rotation;
  v.direction_in_now = now_from_before.translation.normalized();
  v.down_in_before = a.rotation * Eigen::Vector3d(0, 0, -1);
  return v;
}

// A corridor 3 m wide along +x: floor, both walls up to 2.6 m, and a table top at 0.75 m.
std::vector<Eigen::Vector3d> Corridor(std::mt19937& rng, bool with_floor, bool with_table) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < 1500; ++i) {
    const double x = 1.0 + 12.0 * u(rng), kind = u(rng);
    if (kind < 0.4) {
      if (with_floor) out.emplace_back(x, -1.5 + 3.0 * u(rng), 0.0);
    } else if (kind < 0.6) {
      out.emplace_back(x, -1.5, 2.6 * u(rng));
    } else if (kind < 0.8) {
      out.emplace_back(x, 1.5, 2.6 * u(rng));
    } else if (kind < 0.9) {
      if (with_table) out.emplace_back(1.5 + 1.0 * u(rng), -1.4 + 0.6 * u(rng), 0.75);  // the table
    } else {
      out.emplace_back(x, -1.5 + 3.0 * u(rng), 2.6);  // the ceiling
    }
  }
  return out;
}

constexpr double kHeight = 1.4;

std::optional<FloorStep> StepOf(const Views& v, double height_m = kHeight) {
  return StepFromFloor(v.before, v.now, v.now_from_before, v.direction_in_now, v.down_in_before,
                       height_m);
}

Rigid3d Phone(double x, double yaw_deg, double pitch_deg) {
  return CamFromFloor(CamFromFloorRotation(yaw_deg, pitch_deg, 0.0), {x, 0.1, kHeight});
}

TEST(FloorStep, ExactViewsGiveTheStep) {
  std::mt19937 rng(3);
  const std::vector<Eigen::Vector3d> points = Corridor(rng, true, true);
  const Views v = See(points, Phone(0.0, 0.0, 12.0), Phone(0.12, 3.0, 11.0), 0.0, rng);
  const auto step = StepOf(v);
  ASSERT_TRUE(step);
  EXPECT_NEAR(step->step_m, 0.12, 1e-9);
  EXPECT_GE(step->floor_points, 100);
  // The walls' low parts and the table top were left out.
  EXPECT_GT(step->candidates, step->floor_points);
}

TEST(FloorStep, PixelNoiseGivesTheStepWithinAFewPercent) {
  std::mt19937 rng(5);
  const std::vector<Eigen::Vector3d> points = Corridor(rng, true, true);
  for (int trial = 0; trial < 20; ++trial) {
    const Views v = See(points, Phone(0.0, 0.0, 10.0), Phone(0.15, -2.0, 10.0), 0.3, rng);
    const auto step = StepOf(v);
    ASSERT_TRUE(step) << trial;
    EXPECT_NEAR(step->step_m, 0.15, 0.15 * 0.05) << trial;
  }
}

TEST(FloorStep, NoFloorInViewGivesNoStep) {
  std::mt19937 rng(7);
  // Walls and the ceiling only: the walls' points spread over every height. (A table top with
  // no floor in view would pass for the floor: nothing in two views tells them apart.)
  const std::vector<Eigen::Vector3d> points = Corridor(rng, false, false);
  const Views v = See(points, Phone(0.0, 0.0, 12.0), Phone(0.12, 0.0, 12.0), 0.0, rng);
  const auto step = StepOf(v);
  EXPECT_FALSE(step) << step->step_m << " " << step->floor_points << " of " << step->candidates;
}

TEST(FloorStep, LookingUpOrHeldLowOrMismatchedGivesNoStep) {
  std::mt19937 rng(9);
  const std::vector<Eigen::Vector3d> points = Corridor(rng, true, true);
  // Looking 30 degrees up: no ray far enough below the horizon.
  const Views up = See(points, Phone(0.0, 0.0, -30.0), Phone(0.12, 0.0, -30.0), 0.0, rng);
  EXPECT_FALSE(StepOf(up));
  const Views v = See(points, Phone(0.0, 0.0, 12.0), Phone(0.12, 0.0, 12.0), 0.0, rng);
  EXPECT_FALSE(StepOf(v, 0.1));
  std::vector<Eigen::Vector3d> fewer = v.now;
  fewer.pop_back();
  EXPECT_FALSE(StepFromFloor(v.before, fewer, v.now_from_before, v.direction_in_now,
                             v.down_in_before, kHeight));
}

TEST(FloorStep, TheFloorGroupIsTheLargestAndOfTiesTheLowest) {
  // Heights below a camera: 6 at a table top (0.65-0.68 m), 5 on the floor (1.38-1.42 m), 2
  // stray, 2 not below the camera at all.
  const std::vector<double> heights = {0.65, 1.40, 0.66, 1.38, -0.2, 0.67, 1.41, 2.9,
                                       0.68, 1.42, 0.66, 0.0,  1.39, 0.67, 0.3};
  std::vector<size_t> group = FloorGroup(heights, 0.08);
  std::sort(group.begin(), group.end());
  EXPECT_EQ(group, (std::vector<size_t>{0, 2, 5, 8, 10, 13}));
  // One more floor point: as many at both heights, and the floor is the lower one.
  std::vector<double> tie = heights;
  tie.push_back(1.40);
  group = FloorGroup(tie, 0.08);
  std::sort(group.begin(), group.end());
  EXPECT_EQ(group, (std::vector<size_t>{1, 3, 6, 9, 12, 15}));
  EXPECT_TRUE(FloorGroup({}, 0.08).empty());
  EXPECT_TRUE(FloorGroup({-1.0, 0.0}, 0.08).empty());
}

TEST(FloorStep, OptionsAreChecked) {
  EXPECT_FALSE(FloorStepOptions().Check());
  FloorStepOptions o;
  o.height_tolerance = 0;
  EXPECT_TRUE(o.Check());
  o = FloorStepOptions();
  o.min_points = 2;
  EXPECT_TRUE(o.Check());
  o = FloorStepOptions();
  o.min_below_horizon_deg = 90;
  EXPECT_TRUE(o.Check());
}

}  // namespace
}  // namespace camnav
