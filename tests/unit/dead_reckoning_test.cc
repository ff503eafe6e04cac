// Dead reckoning by steps on walks made here: a user walking at 1.2 m/s with steps of 0.6 m,
// fixes for the first metres, a pedometer and an attitude against a reference turned away from
// the floor's.
#include "core/vo/dead_reckoning.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

namespace camnav {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kStepM = 0.6;
constexpr double kSpeed = 1.2;

Eigen::Matrix3d Yaw(double deg) {
  return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// A level camera looking along `heading_deg` on the floor: floor_from_cam.
Eigen::Matrix3d FloorFromCam(double heading_deg) {
  return CamFromFloorRotation(heading_deg, 0.0, 0.0).transpose();
}

struct WalkedFrame {
  double t;
  Eigen::Vector2d position;
  double heading_deg;
  double steps;
};

// 10 frames a second along a path that goes `heading(distance)`; the pedometer counts a step
// each kStepM walked, after `stand_s` of standing.
std::vector<WalkedFrame> Walk(double seconds, const std::function<double(double)>& heading,
                              double stand_s = 0.0) {
  std::vector<WalkedFrame> frames;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  double walked = 0.0;
  for (int i = 0; i <= static_cast<int>(seconds * 10); ++i) {
    const double t = 0.1 * i;
    const double step = t > stand_s && i > 0 ? 0.1 * kSpeed : 0.0;
    const double h = heading(walked);
    p += step * Eigen::Vector2d(std::cos(h * kDeg), std::sin(h * kDeg));
    walked += step;
    frames.push_back({t, p, heading(walked), std::floor(walked / kStepM + 1e-9)});
  }
  return frames;
}

// The attitude: the camera's rotation against a reference turned by `ref_yaw_deg` from the
// floor's (ref_from_cam = ref_from_floor x floor_from_cam).
Eigen::Quaterniond Attitude(double heading_deg, double ref_yaw_deg) {
  return Eigen::Quaterniond(Yaw(ref_yaw_deg) * FloorFromCam(heading_deg));
}

Rigid3d Pose(const WalkedFrame& f) {
  return CamFromFloor(FloorFromCam(f.heading_deg).transpose(),
                      Eigen::Vector3d(f.position.x(), f.position.y(), 1.45));
}

// Runs the walk: fixes on the frames before `fixes_until_s`, then steps alone. Returns the
// dead-reckoned position at each frame after the fixes (or none).
std::vector<std::optional<Eigen::Vector2d>> WalkWith(DeadReckoning& dr,
                                                     const std::vector<WalkedFrame>& frames,
                                                     double fixes_until_s) {
  std::vector<std::optional<Eigen::Vector2d>> out;
  for (const WalkedFrame& f : frames) {
    const Eigen::Quaterniond att = Attitude(f.heading_deg, 40.0);
    dr.Advance(f.t, f.steps, att);
    if (f.t < fixes_until_s) {
      dr.Anchor(f.t, Pose(f), att);
    } else {
      out.push_back(dr.Position());
    }
  }
  return out;
}

TEST(DeadReckoning, NothingWithoutAFixThenTheDefaultStepLength) {
  DeadReckoning dr;
  dr.Advance(0.0, 0.0, Attitude(0.0, 40.0));
  EXPECT_FALSE(dr.Position());
  // One fix: anchored, the step length not measured yet (a fix alone measures nothing).
  const std::vector<WalkedFrame> frames = Walk(1.0, [](double) { return 0.0; });
  dr.Anchor(0.0, Pose(frames[0]), Attitude(0.0, 40.0));
  ASSERT_TRUE(dr.Position());
  EXPECT_FALSE(dr.step_length_measured());
  EXPECT_EQ(dr.step_length_m(), DeadReckoningOptions{}.default_step_m);
  // Half a step off where it starts: the count's phase (the user may be mid-step).
  EXPECT_NEAR(dr.SigmaM(), 0.5 * 0.7, 1e-9);
  // Two steps on: the default's length each, along the attitude's heading tied by the fix.
  dr.Advance(0.1, 1.0, Attitude(0.0, 40.0));
  dr.Advance(2.0, 2.0, Attitude(0.0, 40.0));
  ASSERT_TRUE(dr.Position());
  EXPECT_NEAR(dr.Position()->x(), 2 * DeadReckoningOptions{}.default_step_m, 1e-9);
  EXPECT_NEAR(dr.Position()->y(), 0.0, 1e-9);
  // Off by the default's share of the way, and the count's phase.
  EXPECT_NEAR(dr.SigmaM(), std::hypot(2 * 0.7 * 0.15, 0.5 * 0.7), 0.005);
}

TEST(DeadReckoning, AStraightWalkOnStepsAfterTheFixes) {
  DeadReckoning dr;
  const std::vector<WalkedFrame> frames = Walk(12.0, [](double) { return 30.0; });
  const auto placed = WalkWith(dr, frames, 4.0);
  ASSERT_TRUE(dr.step_length_measured());
  EXPECT_TRUE(dr.step_length_fixed());
  EXPECT_NEAR(dr.step_length_m(), kStepM, 0.03);
  // 8 s (9.6 m) on steps alone: within a step of the truth all the way.
  const size_t first = frames.size() - placed.size();
  for (size_t i = 0; i < placed.size(); ++i) {
    ASSERT_TRUE(placed[i]) << "frame " << first + i;
    EXPECT_LT((*placed[i] - frames[first + i].position).norm(), kStepM) << "frame " << first + i;
  }
  EXPECT_LT((*placed.back() - frames.back().position).norm(), 0.3);
  EXPECT_NEAR(dr.carried_m(), 9.6, 0.7);
  EXPECT_GT(dr.SigmaM(), 0.0);
}

TEST(DeadReckoning, TurnsWithTheAttitude) {
  DeadReckoning dr;
  // Straight for 5 m (fixed), then 90 degrees left after 7 m.
  const std::vector<WalkedFrame> frames =
      Walk(12.0, [](double walked) { return walked < 7.0 ? 0.0 : 90.0; });
  const auto placed = WalkWith(dr, frames, 4.0);
  ASSERT_TRUE(placed.back());
  EXPECT_LT((*placed.back() - frames.back().position).norm(), 0.4);
  EXPECT_GT(placed.back()->y(), 5.0);  // it went left
}

TEST(DeadReckoning, AStandingUserStaysWhereTheyStand) {
  DeadReckoning dr;
  std::vector<WalkedFrame> frames = Walk(6.0, [](double) { return 0.0; });
  const auto placed = WalkWith(dr, frames, 4.0);
  ASSERT_TRUE(placed.back());
  // They stop: the count stops, the frames go on for 3 s.
  const WalkedFrame last = frames.back();
  for (int i = 1; i <= 30; ++i) dr.Advance(last.t + 0.1 * i, last.steps, Attitude(0.0, 40.0));
  ASSERT_TRUE(dr.Position());
  const Eigen::Vector2d at = *dr.Position();
  // At most one step on from where the count stopped, and no further with time.
  EXPECT_LT((at - last.position).norm(), kStepM + 0.05);
  dr.Advance(last.t + 10.0, last.steps, Attitude(0.0, 40.0));
  ASSERT_TRUE(dr.Position());
  EXPECT_NEAR((*dr.Position() - at).norm(), 0.0, 1e-9);
}

TEST(DeadReckoning, AStepCountedWhileTheUserStandsIsNoCadence) {
  // The user stands 3 s at the fixes, and the pedometer counts a step that was not at 0.5 s
  // (the first count, at 0 s, is not a step: it is no cadence's start either); then they walk.
  std::vector<WalkedFrame> frames = Walk(
      11.0, [](double) { return 0.0; }, 3.0);
  for (WalkedFrame& f : frames) {
    if (f.t >= 0.5) f.steps += 1.0;
  }
  DeadReckoningOptions o;
  o.default_step_m = kStepM;  // (no fix measures it: they all come while the user stands)
  DeadReckoning dr(o);
  const auto placed = WalkWith(dr, frames, 2.5);
  const size_t first = frames.size() - placed.size();
  for (size_t i = 0; i < placed.size(); ++i) {
    ASSERT_TRUE(placed[i]) << "frame " << first + i;
    const WalkedFrame& f = frames[first + i];
    // Standing, where they stand; walking, within a step, and not a step behind for good.
    if (f.t <= 3.0) {
      EXPECT_LT((*placed[i] - f.position).norm(), 1e-9) << "frame " << first + i;
    }
    EXPECT_LT((*placed[i] - f.position).norm(), kStepM) << "frame " << first + i;
  }
  EXPECT_LT((*placed.back() - frames.back().position).norm(), 0.25);
}

TEST(DeadReckoning, APedometerThatRestartsLosesThePositionUntilTheNextFix) {
  DeadReckoning dr;
  const std::vector<WalkedFrame> frames = Walk(6.0, [](double) { return 0.0; });
  WalkWith(dr, frames, 4.0);
  ASSERT_TRUE(dr.Position());
  const WalkedFrame& last = frames.back();
  dr.Advance(last.t + 0.1, 0.0, Attitude(0.0, 40.0));  // the count went back to 0
  EXPECT_FALSE(dr.Position());
  // So does a step count with no attitude to turn it.
  DeadReckoning blind;
  WalkWith(blind, frames, 4.0);
  blind.Advance(last.t + 0.1, last.steps + 1, std::nullopt);
  EXPECT_FALSE(blind.Position());
  // The next fix places it again.
  dr.Anchor(last.t + 0.2, Pose(last), Attitude(0.0, 40.0));
  ASSERT_TRUE(dr.Position());
  EXPECT_NEAR((*dr.Position() - last.position).norm(), 0.0, 1e-9);
}

TEST(DeadReckoning, TheStepLengthComesFromStraightStretchesOnly) {
  DeadReckoning dr;
  // Fixes along a square's sides turning every 2.4 m: the chords across the corners are short,
  // and are not taken.
  const std::vector<WalkedFrame> frames =
      Walk(12.0, [](double walked) { return 90.0 * std::floor(walked / 2.4); });
  WalkWith(dr, frames, 12.1);
  ASSERT_TRUE(dr.step_length_measured());
  EXPECT_NEAR(dr.step_length_m(), kStepM, 0.03);
}

// The fixes measure the distance per count, whatever the pedometer misses; one that counts
// nothing measures nothing (and a session then leaves the user to the images:
// SessionOptions::steps_once_measured).
TEST(DeadReckoning, TheFixesMeasureWhatThePedometerCounts) {
  std::vector<WalkedFrame> frames = Walk(8.0, [](double) { return 0.0; });
  for (WalkedFrame& f : frames) f.steps = std::floor(f.steps / 2);  // every other step missed
  DeadReckoning missing;
  WalkWith(missing, frames, 8.1);
  ASSERT_TRUE(missing.step_length_measured());
  EXPECT_NEAR(missing.step_length_m(), 2 * kStepM, 0.06);
  for (WalkedFrame& f : frames) f.steps = 0;
  DeadReckoning none;
  WalkWith(none, frames, 8.1);
  EXPECT_FALSE(none.step_length_measured());
}

// A user located where they stand walks off out of the cameras' view: the fixes measure no
// step, the frames the odometry places in metres do. They move nothing.
TEST(DeadReckoning, TheOdometrysFramesMeasureTheStepLengthToo) {
  const std::vector<WalkedFrame> frames = Walk(
      8.0, [](double) { return 20.0; }, 2.0);
  DeadReckoning dr;
  DeadReckoning unmeasured;
  for (const WalkedFrame& f : frames) {
    const Eigen::Quaterniond att = Attitude(f.heading_deg, 40.0);
    for (DeadReckoning* d : {&dr, &unmeasured}) {
      d->Advance(f.t, f.steps, att);
      if (f.t < 1.5) d->Anchor(f.t, Pose(f), att);
    }
    if (f.t >= 1.5) {
      const std::optional<Eigen::Vector2d> before = dr.Position();
      dr.Measure(f.t, Pose(f));
      ASSERT_TRUE(before && dr.Position());
      EXPECT_EQ((*dr.Position() - *before).norm(), 0.0);
    }
  }
  EXPECT_FALSE(unmeasured.step_length_measured());
  ASSERT_TRUE(dr.step_length_measured());
  EXPECT_FALSE(dr.step_length_fixed());
  EXPECT_NEAR(dr.step_length_m(), kStepM, 0.03);
  // The steps carried the user from the fix where they stood (7.2 m), to within a step.
  ASSERT_TRUE(dr.Position());
  EXPECT_LT((*dr.Position() - frames.back().position).norm(), kStepM);
}

// The odometry's scale drifts between fixes: once the fixes measure the step length, theirs is
// the one taken.
TEST(DeadReckoning, TheFixesStepLengthBeforeTheOdometrys) {
  const std::vector<WalkedFrame> frames = Walk(8.0, [](double) { return 0.0; });
  DeadReckoning dr;
  for (const WalkedFrame& f : frames) {
    const Eigen::Quaterniond att = Attitude(f.heading_deg, 40.0);
    dr.Advance(f.t, f.steps, att);
    if (f.t < 4.0) {
      // The odometry's frames 10 % long.
      Rigid3d long_pose = Pose(f);
      long_pose = CamFromFloor(long_pose.rotation,
                               Eigen::Vector3d(1.1 * f.position.x(), 1.1 * f.position.y(), 1.45));
      if (f.t == 0.0) dr.Anchor(f.t, Pose(f), att);
      dr.Measure(f.t, long_pose);
    } else {
      dr.Anchor(f.t, Pose(f), att);
    }
    if (f.t > 3.5 && f.t < 4.0) {
      ASSERT_FALSE(dr.step_length_fixed());
      EXPECT_NEAR(dr.step_length_m(), 1.1 * kStepM, 0.01);
    }
  }
  ASSERT_TRUE(dr.step_length_fixed());
  EXPECT_NEAR(dr.step_length_m(), kStepM, 0.01);
}

TEST(DeadReckoning, TheUncertaintyOfAPartOfTheWay) {
  DeadReckoning dr;
  const std::vector<WalkedFrame> frames = Walk(12.0, [](double) { return 0.0; });
  WalkWith(dr, frames, 4.0);
  ASSERT_TRUE(dr.step_length_measured());
  const double phase = 0.5 * dr.step_length_m();
  // All of the way since the fix is SigmaM; none of it, the count's phase alone.
  EXPECT_NEAR(dr.SigmaSinceM(0.0), dr.SigmaM(), 1e-12);
  EXPECT_NEAR(dr.SigmaSinceM(dr.carried_m()), phase, 1e-12);
  EXPECT_NEAR(dr.SigmaSinceM(dr.carried_m() + 5.0), phase, 1e-12);
  // Its last 2 m: their share of a measured step's error (the heading is known to a fraction of
  // a degree after the fixes).
  const double last_2m = dr.SigmaSinceM(dr.carried_m() - 2.0);
  EXPECT_GT(last_2m, std::hypot(2.0 * 0.05, phase) - 1e-9);
  EXPECT_LT(last_2m, std::hypot(2.0 * 0.06, phase));
  EXPECT_LT(last_2m, dr.SigmaM());
}

TEST(DeadReckoningOptions, Checks) {
  EXPECT_FALSE(DeadReckoningOptions{}.Check());
  DeadReckoningOptions o;
  o.calibration_m = 0.0;
  EXPECT_TRUE(o.Check());
  o = {};
  o.min_step_m = 1.5;
  EXPECT_TRUE(o.Check());
  o = {};
  o.default_step_m = 2.0;
  EXPECT_TRUE(o.Check());
  o = {};
  o.max_step_gap_s = -1.0;
  EXPECT_TRUE(o.Check());
  o = {};
  o.min_cadence_steps = 4.0;  // more than cadence_steps
  EXPECT_TRUE(o.Check());
  o = {};
  o.overdue_steps = 0.5;
  EXPECT_TRUE(o.Check());
  o = {};
  o.count_phase_share = -0.1;
  EXPECT_TRUE(o.Check());
  o = {};
  o.heading.fix_sigma_deg = 0.0;
  ASSERT_TRUE(o.Check());
  EXPECT_NE(o.Check()->find("heading"), std::string::npos);
}

}  // namespace
}  // namespace camnav
