// The visual odometry's logic on a synthetic world: points with random binary descriptors seen
// by a walking camera (keypoints where the points project, with pixel noise and a few flipped
// descriptor bits). The accuracy on rendered walks is measured by `camnav eval` instead.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <unordered_map>

#include <gtest/gtest.h>

#include "core/vo/bundle.h"
#include "core/vo/tracker.h"

namespace camnav {
namespace {

struct World {
  std::vector<Eigen::Vector3d> points;
  cv::Mat descriptors;  // one 64-byte row per point
};

// Points on the walls, floor and ceiling of a corridor 3 m wide along +x.
World Corridor(std::mt19937& rng, int n) {
  World w;
  std::uniform_real_distribution<double> x(-2.0, 40.0), u(0.0, 1.0);
  w.descriptors = cv::Mat(n, 64, CV_8U);
  for (int i = 0; i < n; ++i) {
    const double side = u(rng);
    Eigen::Vector3d p;
    if (side < 0.35) {
      p = {x(rng), 0.0, 2.6 * u(rng)};
    } else if (side < 0.7) {
      p = {x(rng), 3.0, 2.6 * u(rng)};
    } else if (side < 0.85) {
      p = {x(rng), 3.0 * u(rng), 0.0};
    } else {
      p = {x(rng), 3.0 * u(rng), 2.6};
    }
    w.points.push_back(p);
    for (int b = 0; b < 64; ++b) w.descriptors.at<uchar>(i, b) = static_cast<uchar>(rng() & 255u);
  }
  return w;
}

const Intrinsics kPhone = Intrinsics::FromFieldOfView(640, 480, 65);

// The camera at `centre` looking along heading `yaw_deg` (level).
Rigid3d Pose(const Eigen::Vector3d& centre, double yaw_deg) {
  return CamFromFloor(CamFromFloorRotation(yaw_deg, 0.0, 0.0), centre);
}

Features See(const World& w, const Rigid3d& cam_from_floor, std::mt19937& rng) {
  Features f;
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<int> rows;
  for (size_t i = 0; i < w.points.size(); ++i) {
    const Eigen::Vector3d q = cam_from_floor * w.points[i];
    if (q.z() < 0.3 || q.z() > 25.0) continue;
    const auto px = ProjectToPixel(kPhone, q);
    if (!px || !kPhone.Contains(*px)) continue;
    f.keypoints.emplace_back(static_cast<float>(px->x() + noise(rng)),
                             static_cast<float>(px->y() + noise(rng)), 12.0f);
    rows.push_back(static_cast<int>(i));
  }
  f.descriptors = cv::Mat(static_cast<int>(rows.size()), 64, CV_8U);
  for (size_t r = 0; r < rows.size(); ++r) {
    w.descriptors.row(rows[r]).copyTo(f.descriptors.row(static_cast<int>(r)));
    for (int flip = 0; flip < 6; ++flip) {  // a few bits differ between views
      const int bit = static_cast<int>(rng() % 512u);
      f.descriptors.at<uchar>(static_cast<int>(r), bit / 8) ^= static_cast<uchar>(1u << (bit % 8));
    }
  }
  return f;
}

Fix FixAt(const Rigid3d& cam_from_floor, const Eigen::Vector3d& error = Eigen::Vector3d::Zero()) {
  Fix fix;
  fix.ok = true;
  fix.position_in_floor = CentreInFloor(cam_from_floor) + error;
  fix.cam_from_floor = CamFromFloor(cam_from_floor.rotation, fix.position_in_floor);
  fix.position_covariance = Eigen::Matrix3d::Identity() * 0.05 * 0.05;
  return fix;
}

const Eigen::Vector3d kDown(0.0, 0.0, -1.0);

std::optional<Eigen::Vector3d> GravityIn(const Rigid3d& cam_from_floor) {
  return Eigen::Vector3d(9.81 *
                         (cam_from_floor.rotation * kDown));  // points down, as phones report
}

// Down the corridor's middle at 1 m/s (10 frames a second): frame k at x = 0.1 k.
Rigid3d CorridorPose(int k) { return Pose({0.1 * k, 1.5, 1.4}, 0.0); }

// Frames 0..last of that walk, with a fix up to frame fixed_until; returns the next frame.
// The phone's attitude with a pose: its orientation against a reference turned 40 degrees from
// the floor's, drifting 0.5 degrees a second about the vertical, with 0.1 degrees of noise.
Eigen::Quaterniond AttitudeOf(const Rigid3d& cam_from_floor, double t, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 0.1 * M_PI / 180.0);
  const Eigen::Vector3d wobble(noise(rng), noise(rng), noise(rng));
  return Eigen::Quaterniond(
             Eigen::AngleAxisd((40.0 + 0.5 * t) * M_PI / 180.0, Eigen::Vector3d::UnitZ())) *
         Eigen::Quaterniond(Eigen::AngleAxisd(wobble.norm(), wobble.normalized())) *
         Eigen::Quaterniond(cam_from_floor.rotation.transpose());
}

int WalkDownTheCorridor(Tracker& tracker, const World& w, std::mt19937& rng, int last,
                        int fixed_until, std::mt19937* attitude_rng = nullptr) {
  for (int i = 0; i <= last; ++i) {
    const Rigid3d pose = CorridorPose(i);
    const Fix fix = FixAt(pose);
    const double t = i * 0.1;
    tracker.Track(See(w, pose, rng), t, GravityIn(pose), i <= fixed_until ? &fix : nullptr,
                  attitude_rng ? std::optional(AttitudeOf(pose, t, *attitude_rng)) : std::nullopt);
    tracker.Maintain();
  }
  return last + 1;
}

TEST(VoTracker, NotInitializedWithoutAFix) {
  std::mt19937 rng(1);
  const World w = Corridor(rng, 2500);
  Tracker tracker(kPhone, TrackerOptions{});
  const Rigid3d pose = Pose({0.0, 1.5, 1.4}, 0.0);
  const TrackResult r = tracker.Track(See(w, pose, rng), 0.0, GravityIn(pose), nullptr);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, "NOT_INITIALIZED");
  EXPECT_FALSE(tracker.initialized());
}

// Fixes for the first metre, then 10 m on odometry alone, then a turn.
TEST(VoTracker, TracksBetweenFixesWithLittleDrift) {
  std::mt19937 rng(2);
  const World w = Corridor(rng, 2500);
  Tracker tracker(kPhone, TrackerOptions{});
  double worst_after_fixes = 0.0, end_error = 0.0, walked = 0.0;
  int tracked = 0;
  for (int i = 0; i <= 100; ++i) {
    const double t = i * 0.1;
    const double x = 0.12 * i;
    const Rigid3d pose = Pose({x, 1.5, 1.4}, 0.0);
    const bool with_fix = x <= 1.0;
    const Fix fix = FixAt(pose);
    const TrackResult r =
        tracker.Track(See(w, pose, rng), t, GravityIn(pose), with_fix ? &fix : nullptr);
    tracker.Maintain();
    if (i == 0) continue;
    ASSERT_TRUE(r.ok) << "frame " << i << " " << r.failure;
    const double e = (r.position_in_floor - Eigen::Vector3d(x, 1.5, 1.4)).norm();
    if (!with_fix) {
      ++tracked;
      EXPECT_EQ(r.source, PoseSource::kTracked);
      worst_after_fixes = std::max(worst_after_fixes, e);
      walked = x - 1.0;
      end_error = e;
    }
  }
  EXPECT_GT(tracked, 80);
  EXPECT_GT(tracker.points(), 200u);
  EXPECT_LE(static_cast<int>(tracker.keyframes()), TrackerOptions{}.max_keyframes);
  // Drift: at most 3 % of the distance walked since the last fix.
  EXPECT_LT(end_error, 0.03 * walked) << "walked " << walked;
  EXPECT_LT(worst_after_fixes, 0.3);
}

// A map point's seen_from_shift_m is how far the fixes' corrections have moved the camera that
// made it from where the track placed it: none while no fix corrects the map, and as much as a
// fix 0.4 m to the side moves the map once it does.
TEST(VoTracker, AMapPointsShiftIsHowFarTheFixesMovedItsCamera) {
  std::mt19937 rng(2);
  const World w = Corridor(rng, 2500);
  Tracker tracker(kPhone, TrackerOptions{});
  std::unordered_map<int64_t, double> shift_before;
  Eigen::Vector3d before_fix = Eigen::Vector3d::Zero();
  for (int i = 0; i <= 60; ++i) {
    const Rigid3d pose = Pose({0.12 * i, 1.5, 1.4}, 0.0);
    // Fixes for the first metre; at frame 60, one 0.4 m to the side of where the user is.
    const Fix fix = FixAt(pose, Eigen::Vector3d(0.0, i == 60 ? 0.4 : 0.0, 0.0));
    const bool with_fix = i <= 8 || i == 60;
    if (i == 60) {
      for (const MapPointView& p : tracker.MaturePoints(2))
        shift_before[p.id] = p.seen_from_shift_m;
    }
    const TrackResult r =
        tracker.Track(See(w, pose, rng), 0.1 * i, GravityIn(pose), with_fix ? &fix : nullptr);
    ASSERT_TRUE(r.ok) << "frame " << i << " " << r.failure;
    if (i == 59) before_fix = r.position_in_floor;
    if (i == 60) {
      ASSERT_EQ(r.source, PoseSource::kFix);
      // The correction: the fused position against where the walk's step would have put it.
      const double correction_m =
          (r.position_in_floor - before_fix - Eigen::Vector3d(0.12, 0.0, 0.0)).head<2>().norm();
      ASSERT_GT(correction_m, 0.1);
      int compared = 0;
      for (const MapPointView& p : tracker.MaturePoints(2)) {
        const auto it = shift_before.find(p.id);
        if (it == shift_before.end()) continue;
        // Made after the first metre's fixes and before this one: not moved until now.
        if (p.seen_t_s > 1.0) {
          EXPECT_LT(it->second, 1e-9) << "point " << p.id;
        }
        // The map turns about this frame's camera by the fix's share of the rotation, which is
        // the track's: the points' cameras move by the correction, within a few centimetres.
        EXPECT_NEAR(p.seen_from_shift_m - it->second, correction_m, 0.05) << "point " << p.id;
        ++compared;
      }
      EXPECT_GT(compared, 50);
    }
    tracker.Maintain();
  }
}

// A map point's depth is known as well as its parallax lets it be: along a straight walk, the
// points ahead are seen along nearly one ray, those beside from many angles.
TEST(VoTracker, AMapPointsDepthSigmaGrowsWithItsDepthAcrossTheWalk) {
  std::mt19937 rng(2);
  const World w = Corridor(rng, 2500);
  Tracker tracker(kPhone, TrackerOptions{});
  WalkDownTheCorridor(tracker, w, rng, 40, 10);
  std::vector<double> near, far;
  for (const MapPointView& p : tracker.MaturePoints(3)) {
    ASSERT_GT(p.depth_sigma_m, 0.0);
    ASSERT_TRUE(std::isfinite(p.depth_sigma_m));  // seen from 3 keyframes: some parallax
    const double depth_m = (p.position_in_floor - p.seen_from_in_floor).norm();
    if (depth_m < 4.0) near.push_back(p.depth_sigma_m);
    if (depth_m > 8.0) far.push_back(p.depth_sigma_m);
  }
  ASSERT_GT(near.size(), 20u);
  ASSERT_GT(far.size(), 20u);
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  // Within the semantic map's bound near by (0.1 m here), many times it far ahead (2.0 m).
  EXPECT_LT(median(near), 0.25);  // SemanticMapOptions::max_depth_sigma_m
  EXPECT_GT(median(far), 5.0 * median(near));
}

// Fixes that jitter by as much as the user moves between them (0.15 m sideways, alternately,
// at 0.12 m a frame): the map starts from the images' motion between the first two fixed
// frames, with the fixes for its scale and place, not from the fixes' poses (the map would
// bend with their jitter, and the odometry after the fixes would go astray).
TEST(VoTracker, AMapStartedFromJitteringFixesIsTrueToTheImages) {
  std::mt19937 rng(7);
  const World w = Corridor(rng, 2500);
  Tracker tracker(kPhone, TrackerOptions{});
  double worst_after_fixes = 0.0;
  int tracked = 0;
  for (int i = 0; i <= 50; ++i) {
    const double x = 0.12 * i;
    const Rigid3d pose = Pose({x, 1.5, 1.4}, 0.0);
    const bool with_fix = x <= 1.0;
    const Fix fix = FixAt(pose, Eigen::Vector3d(0.03 * (i % 3 - 1), i % 2 ? 0.15 : -0.15, 0.0));
    const TrackResult r =
        tracker.Track(See(w, pose, rng), i * 0.1, GravityIn(pose), with_fix ? &fix : nullptr);
    tracker.Maintain();
    // Frames 0 and 1 are 0.32 m apart by their fixes, 68 degrees off the way walked: the map
    // waits for frame 2 (0.27 m along it) to start.
    if (i == 1) {
      EXPECT_FALSE(tracker.initialized());
    }
    if (i == 2) {
      EXPECT_TRUE(tracker.initialized());
    }
    if (i == 0) continue;
    ASSERT_TRUE(r.ok) << "frame " << i << " " << r.failure;
    if (with_fix) continue;
    ++tracked;
    EXPECT_EQ(r.source, PoseSource::kTracked);
    worst_after_fixes =
        std::max(worst_after_fixes, (r.position_in_floor - Eigen::Vector3d(x, 1.5, 1.4)).norm());
  }
  EXPECT_GT(tracked, 40);
  EXPECT_LT(worst_after_fixes, 0.3);  // 0.46 m from the fixes' poses
}

TEST(VoTracker, LostOnABlankFrameThenRelocalizedAgainstItsKeyframes) {
  std::mt19937 rng(3);
  const World w = Corridor(rng, 2500);
  Tracker tracker(kPhone, TrackerOptions{});
  int i = WalkDownTheCorridor(tracker, w, rng, 30, 10);
  ASSERT_TRUE(tracker.initialized());
  // The camera is covered for a second; the user stands still meanwhile.
  for (int blank = 0; blank < 10; ++blank, ++i) {
    const TrackResult r = tracker.Track(Features(), i * 0.1, std::nullopt, nullptr);
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.failure, "TRACKING_LOST");
  }
  // Uncovered 0.5 m further on and turned by 20 degrees: far from the motion model's guess.
  const Rigid3d pose = Pose({3.5, 1.3, 1.4}, 20.0);
  const TrackResult r = tracker.Track(See(w, pose, rng), i * 0.1, GravityIn(pose), nullptr);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT((r.position_in_floor - Eigen::Vector3d(3.5, 1.3, 1.4)).norm(), 0.15);
}

TEST(VoTracker, OneStrayFixIsIgnoredTwoThatAgreeRestartTheMap) {
  std::mt19937 rng(4);
  const World w = Corridor(rng, 2500);
  Tracker tracker(kPhone, TrackerOptions{});
  int i = WalkDownTheCorridor(tracker, w, rng, 20, 10);
  const auto pose_at = CorridorPose;
  // A fix 2 m off (a look-alike sign): ignored, the track goes on where it was.
  Fix stray = FixAt(pose_at(i), Eigen::Vector3d(2.0, 0.0, 0.0));
  TrackResult r = tracker.Track(See(w, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), &stray);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.source, PoseSource::kTracked);
  EXPECT_FALSE(r.map_restarted);
  EXPECT_TRUE(r.fix_disagreed) << "the next frame is to be located";
  EXPECT_LT((r.position_in_floor - Eigen::Vector3d(0.1 * i, 1.5, 1.4)).norm(), 0.15);
  ++i;
  // A fix that agrees (5 cm off) is fused.
  Fix good = FixAt(pose_at(i), Eigen::Vector3d(0.05, 0.0, 0.0));
  r = tracker.Track(See(w, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), &good);
  EXPECT_EQ(r.source, PoseSource::kFix);
  EXPECT_FALSE(r.fix_disagreed);
  ++i;
  // Two fixes in a row 1.5 m off that agree with each other: the track was wrong.
  Fix a = FixAt(pose_at(i), Eigen::Vector3d(1.5, 0.0, 0.0));
  r = tracker.Track(See(w, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), &a);
  EXPECT_FALSE(r.map_restarted);
  EXPECT_TRUE(r.fix_disagreed);
  ++i;
  Fix b = FixAt(pose_at(i), Eigen::Vector3d(1.5, 0.0, 0.0));
  r = tracker.Track(See(w, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), &b);
  EXPECT_TRUE(r.map_restarted);
  EXPECT_EQ(r.source, PoseSource::kFix);
  EXPECT_LT((r.position_in_floor - b.position_in_floor).norm(), 1e-9);
  EXPECT_FALSE(tracker.initialized());  // waiting for a second fix to start a new map
}

// After a map built from fixes, a run of fixes 0.35 m to one side of the track, each within
// its own uncertainty (0.2 m) of it: the track that keeps being pulled one way is biased, and
// follows them (TrackerOptions::fix_bias); without the test it closes only a part of the gap.
TEST(VoTracker, ARunOfFixesPullingOneWayIsFollowed) {
  int widened = 0;  // fixes fused with the track's covariance widened by its bias
  const auto gap_after_run = [&widened](const TrackerOptions& o) {
    std::mt19937 rng(5);
    const World w = Corridor(rng, 2500);
    Tracker tracker(kPhone, o);
    int i = WalkDownTheCorridor(tracker, w, rng, 20, 20);
    double gap = 0.0;
    for (int k = 0; k < 20; ++i, ++k) {
      Fix fix = FixAt(CorridorPose(i), Eigen::Vector3d(0.0, 0.35, 0.0));
      fix.position_covariance = Eigen::Matrix3d::Identity() * 0.2 * 0.2;
      const TrackResult r =
          tracker.Track(See(w, CorridorPose(i), rng), i * 0.1, GravityIn(CorridorPose(i)), &fix);
      tracker.Maintain();
      EXPECT_TRUE(r.ok);
      EXPECT_FALSE(r.fix_disagreed);
      if (o.fix_bias.window_s == 0.0) {
        EXPECT_FALSE(r.fix_bias);
      }
      if (r.fix_bias) ++widened;
      gap = (r.position_in_floor - fix.position_in_floor).head<2>().norm();
    }
    return gap;
  };
  TrackerOptions off;
  off.fix_bias.window_s = 0.0;
  const double with_test = gap_after_run(TrackerOptions{});
  EXPECT_GE(widened, 1) << "the run is found";
  const double without = gap_after_run(off);
  std::printf("gap after 20 fixes: %.3f m with the bias test, %.3f m without\n", with_test,
              without);
  EXPECT_LT(with_test, 0.5 * without);
}

// Two fixes that agree with each other and not with the track restart the map, and the fixes
// stop while the user walks on: the last fixed frame starts a map alone, bridged at the walking
// speed the track had (with walking_restart_from_one_fix; without it the user is lost). A later
// fix far enough from the first of those two starts the map again from the pair, within
// init_window_s; later, the map is kept.
TEST(VoTracker, AWalkingUserWhoseFixesStopAfterARestartIsFollowedFromTheLastFix) {
  const auto pose_at = CorridorPose;
  const Eigen::Vector3d off(1.5, 0.0, 0.0);  // the fixes' and the new map's offset from the truth
  const auto walk = [&](const TrackerOptions& o, bool& followed, bool& restarted_from_pair,
                        int frames_without_fix = 8) {
    std::mt19937 rng(4);
    const World w = Corridor(rng, 2500);
    Tracker tracker(kPhone, o);
    int i = WalkDownTheCorridor(tracker, w, rng, 20, 10);
    for (int k = 0; k < 2; ++k, ++i) {
      const Fix fix = FixAt(pose_at(i), off);
      const TrackResult r =
          tracker.Track(See(w, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), &fix);
      tracker.Maintain();
      ASSERT_EQ(r.map_restarted, k == 1);
    }
    followed = true;
    for (int k = 0; k < frames_without_fix; ++k, ++i) {
      const TrackResult r =
          tracker.Track(See(w, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), nullptr);
      tracker.Maintain();
      followed = followed && r.ok &&
                 (r.position_in_floor - (CentreInFloor(pose_at(i)) + off)).norm() < 0.3;
    }
    // 0.9 m on from the first fix of the pair: the pair it waited with starts the map.
    const Fix fix = FixAt(pose_at(i), off);
    const TrackResult r =
        tracker.Track(See(w, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), &fix);
    restarted_from_pair = r.ok && r.map_restarted && tracker.initialized();
    if (frames_without_fix * 0.1 > o.init_window_s) {
      EXPECT_TRUE(r.ok) << r.failure;
      EXPECT_FALSE(r.map_restarted);
      EXPECT_TRUE(tracker.initialized());
    }
  };
  TrackerOptions o;
  ASSERT_TRUE(o.walking_restart_from_one_fix);
  bool followed = false, restarted = false;
  walk(o, followed, restarted);
  EXPECT_TRUE(followed);
  EXPECT_TRUE(restarted);
  // A fix that comes after init_window_s is fused with the provisional map, which is kept.
  walk(o, followed, restarted, static_cast<int>(std::lround(o.init_window_s * 10)) + 5);
  EXPECT_TRUE(followed);
  EXPECT_FALSE(restarted);
  o.walking_restart_from_one_fix = false;
  walk(o, followed, restarted);
  EXPECT_FALSE(followed);
}

// A frame the map cannot place (the camera covered) with a fix: the fix places it and the map is
// kept, for max_fixes_off_map frames in a row; the next such frame starts the map again.
TEST(VoTracker, AFixTheMapCannotPlaceKeepsTheMapForMaxFixesOffMap) {
  std::mt19937 rng(4);
  const World w = Corridor(rng, 2500);
  TrackerOptions o;
  ASSERT_EQ(o.max_fixes_off_map, 1);
  Tracker tracker(kPhone, o);
  int i = WalkDownTheCorridor(tracker, w, rng, 20, 10);
  const auto pose_at = CorridorPose;
  for (int k = 0; k < o.max_fixes_off_map; ++k, ++i) {
    const Fix fix = FixAt(pose_at(i), Eigen::Vector3d(0.03, 0.0, 0.0));
    const TrackResult r = tracker.Track(Features(), i * 0.1, GravityIn(pose_at(i)), &fix);
    ASSERT_TRUE(r.ok) << r.failure;
    EXPECT_EQ(r.source, PoseSource::kFix);
    EXPECT_FALSE(r.map_restarted);
    EXPECT_LT((r.position_in_floor - fix.position_in_floor).norm(), 1e-9);
    EXPECT_TRUE(tracker.initialized());
  }
  // The kept map places the next frame, and that resets the count.
  TrackResult r = tracker.Track(See(w, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), nullptr);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.source, PoseSource::kTracked);
  EXPECT_LT((r.position_in_floor - CentreInFloor(pose_at(i))).norm(), 0.15);
  ++i;
  for (int k = 0; k <= o.max_fixes_off_map; ++k, ++i) {
    const Fix fix = FixAt(pose_at(i));
    r = tracker.Track(Features(), i * 0.1, GravityIn(pose_at(i)), &fix);
    ASSERT_TRUE(r.ok) << r.failure;
    EXPECT_EQ(r.map_restarted, k == o.max_fixes_off_map) << "frame " << k;
  }
  EXPECT_FALSE(tracker.initialized());  // waiting for a second fix to start a new map

  // With 0, the first such frame starts the map again.
  o.max_fixes_off_map = 0;
  Tracker eager(kPhone, o);
  i = WalkDownTheCorridor(eager, w, rng, 20, 10);
  const Fix fix = FixAt(pose_at(i));
  r = eager.Track(Features(), i * 0.1, GravityIn(pose_at(i)), &fix);
  EXPECT_TRUE(r.map_restarted);
}

// A fix 3 m from the motion model's guess, a frame after the last pose, on a frame the map cannot
// place (only points the map does not have in view): farther than the user can have gone, a stray
// one. The frame goes on without it; a second one in a row that agrees with it starts the map
// again.
TEST(VoTracker, AnUnreachableFixOnAFrameTheMapCannotPlaceIsNotTaken) {
  std::mt19937 rng(4);
  const World w = Corridor(rng, 2500);
  const World unmapped = Corridor(rng, 2500);  // other descriptors
  Tracker tracker(kPhone, TrackerOptions{});
  int i = WalkDownTheCorridor(tracker, w, rng, 20, 10);
  const auto pose_at = CorridorPose;
  const Eigen::Vector3d off(3.0, 0.0, 0.0);
  const Fix stray = FixAt(pose_at(i), off);
  TrackResult r =
      tracker.Track(See(unmapped, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), &stray);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, "TRACKING_LOST");
  EXPECT_FALSE(r.map_restarted);
  EXPECT_TRUE(tracker.initialized());
  ++i;
  const Fix again = FixAt(pose_at(i), off);
  r = tracker.Track(See(unmapped, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), &again);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_TRUE(r.map_restarted);
  EXPECT_EQ(r.source, PoseSource::kFix);
  EXPECT_LT((r.position_in_floor - again.position_in_floor).norm(), 1e-9);

  // The gate's other side: 0.5 m off is within what the user can have gone (0.75 m, 2 m/s over
  // 0.1 s and 3 sigma): that fix places the frame and the map is kept.
  Tracker kept(kPhone, TrackerOptions{});
  i = WalkDownTheCorridor(kept, w, rng, 20, 10);
  const Fix near = FixAt(pose_at(i), Eigen::Vector3d(0.5, 0.0, 0.0));
  r = kept.Track(See(unmapped, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), &near);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.source, PoseSource::kFix);
  EXPECT_FALSE(r.map_restarted);
  EXPECT_TRUE(kept.initialized());
}

// Points all around the camera, 4 to 6 m away: what a turn shows.
World Surroundings(std::mt19937& rng) {
  World w;
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), range(4.0, 6.0), up(0.0, 3.0);
  const int n = 1500;
  w.descriptors = cv::Mat(n, 64, CV_8U);
  for (int i = 0; i < n; ++i) {
    const double a = angle(rng), r = range(rng);
    w.points.emplace_back(1.0 + r * std::cos(a), r * std::sin(a), up(rng));
    for (int b = 0; b < 64; ++b) w.descriptors.at<uchar>(i, b) = static_cast<uchar>(rng() & 255u);
  }
  return w;
}

Features Both(const Features& a, const Features& b) {
  Features f = a;
  f.keypoints.insert(f.keypoints.end(), b.keypoints.begin(), b.keypoints.end());
  f.descriptors = a.descriptors.clone();
  f.descriptors.push_back(b.descriptors);
  return f;
}

// The map is built walking down the corridor; the user stops, then turns left by 10 degrees a
// frame while the mapped corridor is hidden (a crowd in front of it): only points the map does
// not have are seen, and none can be triangulated standing still. The rotation between frames
// follows the turn for at most max_turn_s; then the user is lost.
TEST(VoTracker, AQuickTurnIsFollowedForMaxTurnSecondsThenLost) {
  std::mt19937 rng(7);
  const World corridor = Corridor(rng, 2500);
  const World around = Surroundings(rng);
  const TrackerOptions o;
  Tracker tracker(kPhone, o);
  double t = 0.0;
  // Fixes while walking 1 m, then standing still (the surroundings also seen, not yet mapped).
  for (int i = 0; i <= 15; ++i, t += 0.1) {
    const Rigid3d pose = Pose({0.1 * std::min(i, 10), 1.5, 1.4}, 0.0);
    const Fix fix = FixAt(pose);
    const Features seen =
        i <= 10 ? See(corridor, pose, rng) : Both(See(corridor, pose, rng), See(around, pose, rng));
    const TrackResult r = tracker.Track(seen, t, GravityIn(pose), i <= 10 ? &fix : nullptr);
    tracker.Maintain();
    if (i > 10) {
      ASSERT_TRUE(r.ok && r.tracked > 0) << "standing, frame " << i;
    }
  }
  int followed = 0;
  bool lost = false;
  for (int step = 1; step <= 10 && !lost; ++step, t += 0.1) {
    const Rigid3d pose = Pose({1.0, 1.5, 1.4}, 10.0 * step);
    const TrackResult r = tracker.Track(See(around, pose, rng), t, GravityIn(pose), nullptr);
    tracker.Maintain();
    if (!r.ok) {
      EXPECT_EQ(r.failure, "TRACKING_LOST");
      lost = true;
      continue;
    }
    EXPECT_EQ(r.source, PoseSource::kTracked);
    EXPECT_EQ(r.tracked, 0);  // placed by the rotation alone
    EXPECT_NEAR(HeadingDeg(r.cam_from_floor), 10.0 * step, 1.0) << "step " << step;
    EXPECT_LT((r.position_in_floor - Eigen::Vector3d(1.0, 1.5, 1.4)).norm(), 0.1);
    ++followed;
  }
  EXPECT_GE(followed, 3);
  EXPECT_LE(followed, static_cast<int>(o.max_turn_s / 0.1) + 1);
  EXPECT_TRUE(lost);
}

// Down the first corridor to a corner at x = 3 m, where a side corridor the map has none of
// runs along +y; the corner frame sees both. What follows: a quarter circle of 0.6 m radius at
// about 1 m/s, 10 degrees a frame, then 3 m straight on, seeing only the side corridor.
struct Corner {
  World side;
  std::vector<Rigid3d> path;
  double t = 0.0;  // the time of path[0]
  bool corner_tracked = false;
};

Corner WalkToACorner(Tracker& tracker, std::mt19937& rng, std::mt19937* attitude_rng = nullptr) {
  Corner c;
  const World first = Corridor(rng, 2500);
  // The side corridor: the first one's shape turned to run along +y from x0 = 3 m.
  c.side = Corridor(rng, 2500);
  const double x0 = 3.0;
  for (Eigen::Vector3d& p : c.side.points) p = {x0 + 2.1 - p.y(), p.x(), p.z()};
  const int next = WalkDownTheCorridor(tracker, first, rng, 29, 10, attitude_rng);
  const Rigid3d corner = CorridorPose(next);
  c.corner_tracked =
      tracker
          .Track(Both(See(first, corner, rng), See(c.side, corner, rng)), next * 0.1,
                 GravityIn(corner), nullptr,
                 attitude_rng ? std::optional(AttitudeOf(corner, next * 0.1, *attitude_rng))
                              : std::nullopt)
          .ok;
  tracker.Maintain();
  c.t = (next + 1) * 0.1;
  for (int k = 1; k <= 9; ++k) {
    const double a = 10.0 * k * M_PI / 180.0;
    c.path.push_back(Pose({x0 + 0.6 * std::sin(a), 2.1 - 0.6 * std::cos(a), 1.4}, 10.0 * k));
  }
  for (int j = 1; j <= 30; ++j) c.path.push_back(Pose({x0 + 0.6, 2.1 + 0.1 * j, 1.4}, 90.0));
  return c;
}

// Walking round a corner into a corridor the map has none of (the first corridor hidden from the
// turn on): PnP has nothing to match, so the motion between frames bridges the turn (the
// direction of travel from the essential matrix, the step from the walking speed); the bridged
// frames grow the map again and the odometry tracks the new corridor from it.
TEST(VoTracker, ACornerIntoAnUnmappedCorridorIsBridgedAndTheMapRegrows) {
  std::mt19937 rng(9);
  Tracker tracker(kPhone, TrackerOptions{});
  const Corner c = WalkToACorner(tracker, rng);
  ASSERT_TRUE(c.corner_tracked);
  const World& side = c.side;
  const std::vector<Rigid3d>& path = c.path;
  double t = c.t;
  double worst = 0.0;
  int tracked_at_end = 0;
  for (size_t i = 0; i < path.size(); ++i, t += 0.1) {
    const TrackResult r = tracker.Track(See(side, path[i], rng), t, GravityIn(path[i]), nullptr);
    tracker.Maintain();
    ASSERT_TRUE(r.ok) << "frame " << i << " of the turn: " << r.failure;
    EXPECT_NE(r.source, PoseSource::kRelocalized);
    const double e = (r.position_in_floor - CentreInFloor(path[i])).norm();
    worst = std::max(worst, e);
    EXPECT_NEAR(HeadingDeg(r.cam_from_floor), HeadingDeg(path[i]), 3.0) << "frame " << i;
    tracked_at_end = r.tracked;
  }
  EXPECT_GT(tracked_at_end, 50) << "the map has points of the new corridor";
  EXPECT_LT(worst, 0.5) << "over 4 m walked with no fix and no mapped point at the start";
}

// The same corner with no map upkeep after it: the map never regrows, so the motion between
// frames carries the track for max_bridge_s (and max_turn_s) and no longer; then it is lost (the
// session's keyframes of the new corridor have no points to relocalize against).
TEST(VoTracker, ABridgeEndsAfterMaxBridgeSAndTheTrackIsLost) {
  std::mt19937 rng(9);
  TrackerOptions o;
  o.max_bridge_s = 1.0;
  o.max_turn_s = 1.0;  // the tight turn bridges by rotation alone at first: the same limit
  Tracker tracker(kPhone, o);
  const Corner c = WalkToACorner(tracker, rng);
  ASSERT_TRUE(c.corner_tracked);
  const World& side = c.side;
  const std::vector<Rigid3d>& path = c.path;
  double t = c.t;
  std::optional<double> bridged_from, lost_at;
  for (size_t i = 0; i < path.size(); ++i, t += 0.1) {
    const TrackResult r = tracker.Track(See(side, path[i], rng), t, GravityIn(path[i]), nullptr);
    if (r.ok && r.bridged && !bridged_from) bridged_from = t;
    if (!r.ok) {
      EXPECT_EQ(r.failure, "TRACKING_LOST") << "frame " << i;
      if (!lost_at) lost_at = t;
    } else {
      EXPECT_FALSE(lost_at) << "frame " << i << ": placed again with no map and no fix";
      EXPECT_TRUE(!bridged_from || r.bridged) << "frame " << i << ": the map cannot place it";
    }
  }
  ASSERT_TRUE(bridged_from) << "the turn is bridged";
  ASSERT_TRUE(lost_at) << "the bridge ends";
  EXPECT_NEAR(*lost_at - *bridged_from, o.max_bridge_s, 0.15);
}

// The corridor with a textured floor: 1500 more points on it over the first 10 m.
World TiledFloor(std::mt19937& rng, World w) {
  std::uniform_real_distribution<double> x(0.0, 10.0), y(0.0, 3.0);
  const int n = 1500;
  cv::Mat more(n, 64, CV_8U);
  for (int i = 0; i < n; ++i) {
    w.points.emplace_back(x(rng), y(rng), 0.0);
    for (int b = 0; b < 64; ++b) more.at<uchar>(i, b) = static_cast<uchar>(rng() & 255u);
  }
  w.descriptors.push_back(more);
  return w;
}

// A user standing at (1, 1.5) facing -90 degrees for 2 s (20 frames), then turning by
// `step_deg` a frame for `turn_frames` frames, where they stand.
std::vector<Rigid3d> StandThenTurn(int turn_frames, double step_deg) {
  std::vector<Rigid3d> path;
  for (int i = 0; i < 20; ++i) path.push_back(Pose({1.0, 1.5, 1.4}, -90.0));
  for (int k = 1; k <= turn_frames; ++k)
    path.push_back(Pose({1.0, 1.5, 1.4}, -90.0 + step_deg * k));
  return path;
}

// A user located where they stand (2 s of fixes at one spot, facing the corridor's wall), who
// then turns down the corridor over 1 s and walks 3 m with no fix: there is no map (the fixes
// are not apart), so the last fixed frame starts one without points, the turn is bridged by the
// rotation about where they stand, the steps by the essential matrix scaled from the floor, and
// the bridged frames grow the map that tracks the rest.
TEST(VoTracker, AUserLocatedWhereTheyStandIsFollowedThroughTheTurnAndAway) {
  std::mt19937 rng(11);
  const World w = TiledFloor(rng, Corridor(rng, 3000));
  Tracker tracker(kPhone, TrackerOptions{});
  std::vector<Rigid3d> path = StandThenTurn(10, 9.0);
  for (int j = 1; j <= 25; ++j) path.push_back(Pose({1.0 + 0.12 * j, 1.5, 1.4}, 0.0));
  double worst = 0.0;
  int bridged = 0;
  TrackResult r;
  for (size_t i = 0; i < path.size(); ++i) {
    const Fix fix = FixAt(path[i]);
    r = tracker.Track(See(w, path[i], rng), 0.1 * static_cast<double>(i), GravityIn(path[i]),
                      i < 20 ? &fix : nullptr);
    tracker.Maintain();
    ASSERT_TRUE(r.ok) << "frame " << i << ": " << r.failure;
    if (i < 20) {
      EXPECT_FALSE(tracker.initialized()) << "the fixes are not apart: no map yet";
      continue;
    }
    bridged += r.bridged ? 1 : 0;
    worst = std::max(worst, (r.position_in_floor - CentreInFloor(path[i])).norm());
    EXPECT_NEAR(HeadingDeg(r.cam_from_floor), HeadingDeg(path[i]), 3.0) << "frame " << i;
  }
  EXPECT_GE(bridged, 10) << "the turn and the first steps are bridged";
  EXPECT_FALSE(r.bridged) << "the map tracks the end of the walk";
  EXPECT_GT(r.tracked, 50);
  EXPECT_LT(worst, 0.3) << "over 3 m walked from a standing fix";
}

// The user of AUserLocatedWhereTheyStandIsFollowedThroughTheTurnAndAway, with the phone's
// attitude, which from the turn on says the camera faces `attitude_off_deg` further left than
// it does, tracked with `o`. Returns the heading's error (degrees) of the first walking frame,
// which is bridged.
double BridgedHeadingErrorDeg(const TrackerOptions& o, double attitude_off_deg) {
  std::mt19937 rng(11);
  const World w = TiledFloor(rng, Corridor(rng, 3000));
  Tracker tracker(kPhone, o);
  std::vector<Rigid3d> path = StandThenTurn(10, 9.0);
  path.push_back(Pose({1.12, 1.5, 1.4}, 0.0));
  TrackResult r;
  for (size_t i = 0; i < path.size(); ++i) {
    const Fix fix = FixAt(path[i]);
    const double t = 0.1 * static_cast<double>(i);
    const double off = i < 20 ? 0.0 : attitude_off_deg;
    r = tracker.Track(See(w, path[i], rng), t, GravityIn(path[i]), i < 20 ? &fix : nullptr,
                      AttitudeOf(Pose(CentreInFloor(path[i]), HeadingDeg(path[i]) + off), t, rng));
    tracker.Maintain();
    if (!r.ok) ADD_FAILURE() << "frame " << i << ": " << r.failure;
  }
  EXPECT_TRUE(r.bridged) << "the first step is bridged";
  return std::remainder(HeadingDeg(r.cam_from_floor) - HeadingDeg(path.back()), 360.0);
}

TEST(VoTracker, ABridgedFramesHeadingIsHeldToTheAttitudesTheFixesTieToTheFloor) {
  const TrackerOptions held_options;
  ASSERT_GT(held_options.heading_max_sigma_deg, 0.0) << "held by default";
  // Held: most of the way to the attitude's heading (2.0 of 2.5 degrees: the track's heading
  // after the fixes' 0.5 and a bridged turn of ten 9-degree frames is worth 0.75 degrees, the
  // attitude's 0.3-0.4).
  const double held = BridgedHeadingErrorDeg(held_options, 2.5);
  EXPECT_GT(held, 1.5);
  EXPECT_LT(held, 2.6);
  // Unused: the bridge follows the images.
  TrackerOptions o;
  o.heading_max_sigma_deg = 0.0;
  EXPECT_NEAR(BridgedHeadingErrorDeg(o, 2.5), 0.0, 0.5);
  // Within heading_min_correction_deg of the attitude's heading: left as it is.
  o = TrackerOptions{};
  o.heading_min_correction_deg = 3.5;
  EXPECT_NEAR(BridgedHeadingErrorDeg(o, 2.5), 0.0, 0.5);
  // A prediction more uncertain than heading_max_sigma_deg (1 s after the fixes: more than a
  // hundredth of a degree): not used.
  o = TrackerOptions{};
  o.heading_max_sigma_deg = 0.01;
  EXPECT_NEAR(BridgedHeadingErrorDeg(o, 2.5), 0.0, 0.5);
  // An attitude turning faster than heading_max_rate_deg_s since the last frame (its noise alone
  // turns it by about a degree a second): not used.
  o = TrackerOptions{};
  o.heading_max_rate_deg_s = 0.01;
  EXPECT_NEAR(BridgedHeadingErrorDeg(o, 2.5), 0.0, 0.5);
}

// Round the corner (bridged, with no map upkeep) with the phone's attitude from the first fix on,
// tracked with `o`; from the turn on the attitude says the camera faces `attitude_off_deg`
// further left than it does. Returns the heading's error (degrees) of the last bridged frame,
// 1.5 m down the new corridor.
double WalkingBridgeHeadingErrorDeg(TrackerOptions o, double attitude_off_deg) {
  std::mt19937 rng(9);
  std::mt19937 attitude_rng(5);
  o.max_turn_s = 1.0;  // (the tight turn bridges by rotation alone at first)
  Tracker tracker(kPhone, o);
  const Corner c = WalkToACorner(tracker, rng, &attitude_rng);
  EXPECT_TRUE(c.corner_tracked);
  double t = c.t;
  double error = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 0; i < 24; ++i, t += 0.1) {
    const Rigid3d& pose = c.path[i];
    const Rigid3d seen_by_attitude = CamFromFloor(
        CamFromFloorRotation(HeadingDeg(pose) + attitude_off_deg, 0.0, 0.0), CentreInFloor(pose));
    const TrackResult r = tracker.Track(See(c.side, pose, rng), t, GravityIn(pose), nullptr,
                                        AttitudeOf(seen_by_attitude, t, attitude_rng));
    if (!r.ok || !r.bridged) {
      ADD_FAILURE() << "frame " << i << " not bridged: " << r.failure;
      break;
    }
    error = std::remainder(HeadingDeg(r.cam_from_floor) - HeadingDeg(pose), 360.0);
  }
  return error;
}

// A walking user's bridge follows the images' rotation by default
// (heading_standing_bridges_only), as with the hold unused, also where the images' rotation
// gathers degrees round the corner (4.6 here) and the attitude is true; held in every bridge, it
// goes toward the attitude's (to 2.1 degrees off).
TEST(VoTracker, AWalkingUsersBridgeIsHeldOnlyWhenEveryBridgeIs) {
  TrackerOptions unused;
  unused.heading_max_sigma_deg = 0.0;
  const double followed = WalkingBridgeHeadingErrorDeg(TrackerOptions{}, 0.0);
  EXPECT_DOUBLE_EQ(followed, WalkingBridgeHeadingErrorDeg(unused, 0.0));
  EXPECT_GT(followed, 3.0) << "the images' rotation gathers degrees round the corner";
  TrackerOptions every;
  every.heading_standing_bridges_only = false;
  EXPECT_LT(WalkingBridgeHeadingErrorDeg(every, 0.0), followed - 1.5);
}

// A user located where they stand who then turns slowly on the spot for 4 s (3 degrees a frame):
// the frames after the last fix that are placed, with the standing turn's limit `limit_s` and the
// walk's max_bridge_s at 3 s.
int PlacedThroughASlowStandingTurn(double limit_s) {
  std::mt19937 rng(11);
  const World w = TiledFloor(rng, Corridor(rng, 3000));
  TrackerOptions o;
  o.max_standing_turn_s = limit_s;
  o.max_bridge_s = 3.0;
  Tracker tracker(kPhone, o);
  const std::vector<Rigid3d> path = StandThenTurn(40, 3.0);
  int placed = 0;
  for (size_t i = 0; i < path.size(); ++i) {
    const Fix fix = FixAt(path[i]);
    const TrackResult r = tracker.Track(See(w, path[i], rng), 0.1 * static_cast<double>(i),
                                        GravityIn(path[i]), i < 20 ? &fix : nullptr);
    tracker.Maintain();
    if (i >= 20 && r.ok) ++placed;
  }
  return placed;
}

TEST(VoTracker, AStandingUsersTurnIsBridgedForMaxStandingTurnS) {
  const int short_limit = PlacedThroughASlowStandingTurn(1.0);
  const int long_limit = PlacedThroughASlowStandingTurn(2.5);
  EXPECT_NEAR(short_limit, 10, 2) << "1 s of the turn";
  EXPECT_NEAR(long_limit, 25, 2) << "2.5 s of the turn";
}

// A user located where they stand by fixes that scatter by a few centimetres (as the cameras'
// do), the last two 3 cm apart, who then turns on the spot for 2 s (3 degrees a frame): the turn
// is bridged about where they stand. The motion model's velocity from those two fixes (0.3 m/s)
// is their noise, not a walk: carried through the turn it put the user 0.6 m away.
TEST(VoTracker, AStandingUsersTurnAfterScatteredFixesStaysWhereTheyStand) {
  std::mt19937 rng(11);
  const World w = TiledFloor(rng, Corridor(rng, 3000));
  Tracker tracker(kPhone, TrackerOptions{});
  const std::vector<Rigid3d> path = StandThenTurn(20, 3.0);
  const Eigen::Vector3d stood = CentreInFloor(path[0]);
  double worst_m = 0.0;
  int placed = 0;
  for (size_t i = 0; i < path.size(); ++i) {
    const double side = i == 19 ? 0.015 : (i % 2 == 0 ? -0.015 : 0.01);
    const Fix fix = FixAt(path[i], Eigen::Vector3d(side, 0.0, 0.0));
    const TrackResult r = tracker.Track(See(w, path[i], rng), 0.1 * static_cast<double>(i),
                                        GravityIn(path[i]), i < 20 ? &fix : nullptr);
    tracker.Maintain();
    if (i < 20 || !r.ok) continue;
    ++placed;
    worst_m = std::max(worst_m, (r.position_in_floor - stood).head<2>().norm());
  }
  EXPECT_GE(placed, 15) << "the turn is bridged (max_standing_turn_s)";
  EXPECT_LT(worst_m, 0.05) << "where the last fixes put the user, 1.5 cm from where they stand";
}

// Round the corner with the phone's attitude, which turns `jump_deg` more than the images on the
// fourth bridged frame (and keeps that offset): the heading error of that frame. Beyond
// bridge_attitude_agreement_deg the images' rotation is not believed and the attitude's is taken;
// within it, the images' own.
double HeadingErrorAfterAnAttitudeJump(double jump_deg, double agreement_deg) {
  std::mt19937 rng(9);
  TrackerOptions o;
  o.bridge_attitude_agreement_deg = agreement_deg;
  Tracker tracker(kPhone, o);
  const Corner c = WalkToACorner(tracker, rng);
  if (!c.corner_tracked) return -1.0;
  double t = c.t;
  for (size_t i = 0; i < 4; ++i, t += 0.1) {
    const Rigid3d& pose = c.path[i];
    const Rigid3d seen_by_attitude =
        i == 3 ? CamFromFloor(CamFromFloorRotation(HeadingDeg(pose) + jump_deg, 0.0, 0.0),
                              CentreInFloor(pose))
               : pose;
    const TrackResult r = tracker.Track(See(c.side, pose, rng), t, GravityIn(pose), nullptr,
                                        AttitudeOf(seen_by_attitude, t, rng));
    tracker.Maintain();
    if (!r.ok || !r.bridged) return -1.0;
    if (i == 3) return std::abs(HeadingDeg(r.cam_from_floor) - HeadingDeg(pose));
  }
  return -1.0;
}

// `heading_error(jump_deg, agreement_deg)` (negative: not placed) with the attitude `jump_deg`
// away from the images: beyond `agreement_deg` the attitude's turn is taken (the heading follows
// it, to within `tolerance_deg`); with the rule off (0), or within the agreement, the images'
// rotation stays.
void ExpectTheAttitudesTurnOnlyBeyondTheAgreement(double (*heading_error)(double, double),
                                                  double jump_deg, double agreement_deg,
                                                  double small_jump_deg, double tolerance_deg) {
  const double taken = heading_error(jump_deg, agreement_deg);
  ASSERT_GE(taken, 0.0) << "placed";
  EXPECT_NEAR(taken, jump_deg, tolerance_deg);
  const double off = heading_error(jump_deg, 0.0);
  ASSERT_GE(off, 0.0);
  EXPECT_LT(off, tolerance_deg);
  const double within = heading_error(small_jump_deg, agreement_deg);
  ASSERT_GE(within, 0.0);
  EXPECT_LT(within, tolerance_deg);
}

TEST(VoTracker, ABridgedStepTakesTheAttitudesTurnWhenTheImagesDisagreeWithIt) {
  // The frames round the corner are bridged; 6 degrees apart beyond an agreement of 3.
  ExpectTheAttitudesTurnOnlyBeyondTheAgreement(HeadingErrorAfterAnAttitudeJump, 6.0, 3.0, 2.0, 1.0);
}

// The map started from fixes down the corridor, the phone's attitude turned by `jump_deg` from
// the second frame on (as if the images' turn between the two fixed frames were off by that
// much against it): how far the started map's heading is from the true one.
double StartHeadingErrorWithTheAttitudeTurnedBy(double jump_deg, double agreement_deg) {
  std::mt19937 rng(5);
  const World w = Corridor(rng, 2500);
  TrackerOptions o;
  o.init_attitude_agreement_deg = agreement_deg;
  Tracker tracker(kPhone, o);
  for (int i = 0; i <= 10; ++i) {
    const Rigid3d pose = CorridorPose(i);
    const Fix fix = FixAt(pose);
    const double t = 0.1 * i;
    const Rigid3d seen_by_attitude =
        i == 0 ? pose
               : CamFromFloor(CamFromFloorRotation(HeadingDeg(pose) + jump_deg, 0.0, 0.0),
                              CentreInFloor(pose));
    const TrackResult r = tracker.Track(See(w, pose, rng), t, GravityIn(pose), &fix,
                                        AttitudeOf(seen_by_attitude, t, rng));
    tracker.Maintain();
    if (tracker.initialized()) return std::abs(HeadingDeg(r.cam_from_floor) - HeadingDeg(pose));
  }
  return -1.0;
}

TEST(VoTracker, AMapStartsWithTheAttitudesTurnWhenTheImagesDisagreeWithIt) {
  // 3 degrees apart beyond an agreement of 1 (the default).
  ExpectTheAttitudesTurnOnlyBeyondTheAgreement(StartHeadingErrorWithTheAttitudeTurnedBy, 3.0, 1.0,
                                               0.5, 0.5);
}

// Only `keep` of a frame's features (a blurred frame: few corners).
Features Blurred(const Features& f, size_t keep) {
  Features out;
  for (size_t i = 0; i < std::min(keep, f.keypoints.size()); ++i) {
    out.keypoints.push_back(f.keypoints[i]);
  }
  out.descriptors = f.descriptors.rowRange(0, static_cast<int>(out.keypoints.size())).clone();
  return out;
}

// A user located where they stand who turns away fast: the frames of the turn are blurred (5
// corners each, nothing to match). With the phone's attitude the turn is followed all the same,
// and the steps after it; without it the track is lost in the turn.
int FollowedThroughABlurredTurn(bool with_attitude, double& worst_m, double& worst_deg) {
  std::mt19937 rng(11);
  const World w = TiledFloor(rng, Corridor(rng, 3000));
  Tracker tracker(kPhone, TrackerOptions{});
  std::vector<Rigid3d> path = StandThenTurn(8, 15.0);
  for (int j = 1; j <= 25; ++j) path.push_back(Pose({1.0 + 0.12 * j, 1.5, 1.4}, 30.0 - 3.0 * j));
  worst_m = worst_deg = 0.0;
  for (size_t i = 0; i < path.size(); ++i) {
    const Fix fix = FixAt(path[i]);
    const double t = 0.1 * static_cast<double>(i);
    const Features seen =
        i >= 20 && i < 28 ? Blurred(See(w, path[i], rng), 5) : See(w, path[i], rng);
    const TrackResult r =
        tracker.Track(seen, t, GravityIn(path[i]), i < 20 ? &fix : nullptr,
                      with_attitude ? std::optional(AttitudeOf(path[i], t, rng)) : std::nullopt);
    tracker.Maintain();
    if (!r.ok) return static_cast<int>(i);
    worst_m = std::max(worst_m, (r.position_in_floor - CentreInFloor(path[i])).norm());
    worst_deg = std::max(worst_deg, std::abs(HeadingDeg(r.cam_from_floor) - HeadingDeg(path[i])));
  }
  return static_cast<int>(path.size());
}

TEST(VoTracker, ABlurredTurnIsFollowedByThePhonesAttitude) {
  double worst_m = 0.0, worst_deg = 0.0;
  EXPECT_EQ(FollowedThroughABlurredTurn(true, worst_m, worst_deg), 53) << "every frame placed";
  EXPECT_LT(worst_deg, 2.0);
  EXPECT_LT(worst_m, 0.3);
  const int without = FollowedThroughABlurredTurn(false, worst_m, worst_deg);
  EXPECT_GE(without, 20);
  EXPECT_LT(without, 30) << "without the attitude the turn is lost";
}

// A user located where they stand turns away at 150 degrees a second: the frames of the turn
// keep `corners` corners, and the attitude lags the images by 20 ms (3 degrees), so the few
// matches left show a step where there is none. Returns the first frame not placed.
int FollowedThroughAFastTurn(size_t corners, double& worst_m) {
  std::mt19937 rng(11);
  const World w = TiledFloor(rng, Corridor(rng, 3000));
  Tracker tracker(kPhone, TrackerOptions{});
  std::vector<Rigid3d> path = StandThenTurn(8, 15.0);
  for (int j = 1; j <= 10; ++j) path.push_back(Pose({1.0, 1.5, 1.4}, 30.0));
  worst_m = 0.0;
  for (size_t i = 0; i < path.size(); ++i) {
    const Fix fix = FixAt(path[i]);
    const double t = 0.1 * static_cast<double>(i);
    const bool turning = i >= 20 && i < 28;
    const Features seen = turning ? Blurred(See(w, path[i], rng), corners) : See(w, path[i], rng);
    const Rigid3d lagging = turning ? Pose({1.0, 1.5, 1.4}, HeadingDeg(path[i]) - 3.0) : path[i];
    const TrackResult r = tracker.Track(seen, t, GravityIn(path[i]), i < 20 ? &fix : nullptr,
                                        AttitudeOf(lagging, t, rng));
    tracker.Maintain();
    if (!r.ok) return static_cast<int>(i);
    worst_m = std::max(worst_m, (r.position_in_floor - CentreInFloor(path[i])).norm());
  }
  return static_cast<int>(path.size());
}

TEST(VoTracker, AStandingUsersFastTurnIsATurnWhereTheyStand) {
  double worst_m = 0.0;
  for (size_t corners : {size_t{12}, size_t{40}}) {
    EXPECT_EQ(FollowedThroughAFastTurn(corners, worst_m), 38) << corners << " corners";
    EXPECT_LT(worst_m, 0.3) << corners << " corners";
  }
}

// Down the corridor at 1 m/s past a plain wall close by: frames 31-45 show almost nothing (3
// corners each). The phone sends its attitude with every frame but `no_attitude_at`.
struct PastAPlainWall {
  std::vector<bool> placed;  // per frame
  double worst_m = 0.0;      // over the placed frames
  bool tracked_at_end = false;
  int FirstNotPlaced() const {
    return static_cast<int>(std::find(placed.begin(), placed.end(), false) - placed.begin());
  }
};

// What a passer-by filling the view shows: the same 200 corners in every frame (they move with
// the phone), none of them in the map.
Features PasserBy(std::mt19937& rng) {
  static const Features person = [] {
    std::mt19937 r(99);
    std::uniform_real_distribution<float> x(20.0f, 620.0f), y(20.0f, 460.0f);
    Features f;
    for (int i = 0; i < 200; ++i) f.keypoints.emplace_back(x(r), y(r), 12.0f);
    f.descriptors = cv::Mat(200, 64, CV_8U);
    for (int row = 0; row < 200; ++row) {
      for (int col = 0; col < 64; ++col)
        f.descriptors.at<uchar>(row, col) = static_cast<uchar>(r());
    }
    return f;
  }();
  Features f = person;
  f.descriptors = person.descriptors.clone();
  std::normal_distribution<float> noise(0.0f, 0.3f);
  for (cv::KeyPoint& k : f.keypoints) k.pt += cv::Point2f(noise(rng), noise(rng));
  return f;
}

// A walk at 1 m/s whose frames 31-45 show a plain wall (3 corners), or a passer-by.
PastAPlainWall WalkPastAPlainWall(const TrackerOptions& o, bool with_attitude,
                                  int no_attitude_at = -1, bool passer_by = false) {
  std::mt19937 rng(12);
  const World w = Corridor(rng, 3000);
  Tracker tracker(kPhone, o);
  PastAPlainWall out;
  for (int i = 0; i < 60; ++i) {
    const Rigid3d pose = CorridorPose(i);
    const Fix fix = FixAt(pose);
    const double t = 0.1 * i;
    const bool hidden = i > 30 && i <= 45;
    const Features seen = !hidden     ? See(w, pose, rng)
                          : passer_by ? PasserBy(rng)
                                      : Blurred(See(w, pose, rng), 3);
    const bool attitude = with_attitude && i != no_attitude_at;
    const TrackResult r =
        tracker.Track(seen, t, GravityIn(pose), i <= 10 ? &fix : nullptr,
                      attitude ? std::optional(AttitudeOf(pose, t, rng)) : std::nullopt);
    tracker.Maintain();
    out.placed.push_back(r.ok);
    if (!r.ok) continue;
    out.worst_m = std::max(out.worst_m, (r.position_in_floor - CentreInFloor(pose)).norm());
    out.tracked_at_end = r.source == PoseSource::kTracked && !r.bridged;
  }
  return out;
}

TEST(VoTracker, AWalkPastAPlainWallIsCarriedByTheAttitudeForMaxBlindS) {
  const PastAPlainWall walk = WalkPastAPlainWall(TrackerOptions{}, true);
  EXPECT_EQ(walk.FirstNotPlaced(), 60) << "1.5 s with nothing to see, within max_blind_s";
  EXPECT_LT(walk.worst_m, 0.3);
  EXPECT_TRUE(walk.tracked_at_end) << "the map places the frames after the wall again";
  // Without the attitude, or with less time than the wall takes: lost on the wall.
  EXPECT_EQ(WalkPastAPlainWall(TrackerOptions{}, false).FirstNotPlaced(), 31);
  TrackerOptions short_blind;
  short_blind.max_blind_s = 1.0;
  const int lost_at = WalkPastAPlainWall(short_blind, true).FirstNotPlaced();
  EXPECT_GE(lost_at, 40);
  EXPECT_LE(lost_at, 42);
}

// A passer-by fills the view for 1.5 s: the matches between frames show no step and no turn
// but the attitude's, so the frames are carried along the motion model at the walking speed, as
// a blind frame is. Without the attitude they are a turn in place (max_turn_s), then lost.
TEST(VoTracker, APasserByFillingTheViewIsCarriedAtTheWalkingSpeed) {
  const PastAPlainWall walk = WalkPastAPlainWall(TrackerOptions{}, true, -1, true);
  EXPECT_EQ(walk.FirstNotPlaced(), 60);
  EXPECT_LT(walk.worst_m, 0.3);
  EXPECT_TRUE(walk.tracked_at_end);
  const int lost_at = WalkPastAPlainWall(TrackerOptions{}, false, -1, true).FirstNotPlaced();
  EXPECT_GE(lost_at, 31);
  EXPECT_LE(lost_at, 38);
}

// A user walks off at 1 m/s from their first fix; the fixes end after 1.2 s and a plain wall
// follows at once: its frames are carried at the walking speed, which the map measured from the
// fixes' steps. Smoothed from 0 it would have been 0.72 m/s (0.1 of the gap a frame, over 12
// steps), and the wall's 1 s carried 0.27 m short.
TEST(VoTracker, TheWalkingSpeedFromTheFirstFixesIsTheUsersPace) {
  std::mt19937 rng(12);
  const World w = Corridor(rng, 3000);
  Tracker tracker(kPhone, TrackerOptions{});
  int carried = 0;
  double behind_m = 0.0;
  for (int i = 0; i <= 22; ++i) {
    const Rigid3d pose = CorridorPose(i);
    const Fix fix = FixAt(pose);
    const double t = 0.1 * i;
    const bool wall = i > 12;
    const TrackResult r =
        tracker.Track(wall ? Blurred(See(w, pose, rng), 3) : See(w, pose, rng), t, GravityIn(pose),
                      wall ? nullptr : &fix, AttitudeOf(pose, t, rng));
    tracker.Maintain();
    if (!wall) continue;
    ASSERT_TRUE(r.ok) << "frame " << i << ": " << r.failure;
    ASSERT_TRUE(r.bridged) << "frame " << i;
    ++carried;
    behind_m = CentreInFloor(pose).x() - r.position_in_floor.x();
  }
  EXPECT_EQ(carried, 10);
  EXPECT_LT(std::abs(behind_m), 0.08) << "after 1 s carried";
}

// The wall's first frame comes without the attitude, so it is lost, and the motion model loses
// the user's velocity with it: the frames after are not carried through the wall (a centre
// that stands still while the user walks on), only turned about the last pose for max_turn_s.
TEST(VoTracker, AWallAfterALostFrameIsNotCarried) {
  const TrackerOptions o;
  const PastAPlainWall walk = WalkPastAPlainWall(o, true, 31);
  EXPECT_FALSE(walk.placed[31]);
  const auto wall_placed = std::count(walk.placed.begin() + 32, walk.placed.begin() + 46, true);
  EXPECT_LE(wall_placed, static_cast<long>(std::lround(o.max_turn_s / 0.1)) + 1)
      << "of the wall's 14 frames after the lost one";
}

// The same without the floor in view (a phone held level in a corridor whose floor has no
// texture): the steps have no length, so the track is lost once the user walks.
TEST(VoTracker, AStandingUserWhoWalksOffWithNoFloorInViewIsLost) {
  std::mt19937 rng(11);
  World w = Corridor(rng, 3000);
  for (Eigen::Vector3d& p : w.points) {
    if (p.z() == 0.0) p.z() = 2.6;  // the floor's points go to the ceiling
  }
  Tracker tracker(kPhone, TrackerOptions{});
  bool lost = false;
  int i = 0;
  for (; i < 55 && !lost; ++i) {
    const Rigid3d pose = i < 20   ? Pose({1.0, 1.5, 1.4}, -90.0)
                         : i < 30 ? Pose({1.0, 1.5, 1.4}, -90.0 + 9.0 * (i - 19))
                                  : Pose({1.0 + 0.12 * (i - 29), 1.5, 1.4}, 0.0);
    const Fix fix = FixAt(pose);
    const TrackResult r =
        tracker.Track(See(w, pose, rng), 0.1 * i, GravityIn(pose), i < 20 ? &fix : nullptr);
    tracker.Maintain();
    if (!r.ok) {
      EXPECT_EQ(r.failure, "TRACKING_LOST");
      lost = true;
    } else if (i >= 30) {
      EXPECT_LT((r.position_in_floor - CentreInFloor(pose)).norm(), 0.5) << "frame " << i;
    }
  }
  EXPECT_TRUE(lost);
  EXPECT_GE(i, 30) << "the turn in place is followed";
  EXPECT_FALSE(tracker.initialized()) << "the map that never got points is gone";
  const Rigid3d later = Pose({4.0, 1.5, 1.4}, 0.0);
  const TrackResult next = tracker.Track(See(w, later, rng), 0.1 * i, GravityIn(later), nullptr);
  EXPECT_EQ(next.failure, "NOT_INITIALIZED");
}

// A user located where they stand turns down the corridor and walks off, its floor at first
// out of sight (its points on the ceiling: the steps have no length; taken for the standing
// user's turn for max_blind_s, here 0.2 s, then the map with no points is lost), in view from
// the sixth step on. With the phone's attitude, a frame within max_resume_s of the last placed
// one starts the map again where the user was last placed, turned as the attitude says, and the
// floor's steps carry the walk on; without it, or with max_resume_s 0, the map stays lost until
// a fix.
struct AfterWalkingOff {
  int placed = 0;   // frames placed after the loss
  int resumed = 0;  // frames that started a map again
  double worst_m = 0.0, worst_deg = 0.0;
  // The position error at frame 40 (1 s after the floor comes into view) and at the last frame
  // (2.9 m further on).
  double error_at_40_m = 0.0, error_at_end_m = 0.0;
  // The resumed frame's horizontal position uncertainty, and the least of the map's points'
  // seen_from_sigma_m at the end (infinity: no points).
  double resumed_sigma_m = 0.0;
  double least_point_sigma_m = std::numeric_limits<double>::infinity();
  int lost_frames_wanting_features = 0;  // UsesFeatures with no map
};
AfterWalkingOff WalkOffOutOfSight(bool with_attitude, double max_resume_s,
                                  double max_resume_attitude_age_s = 30.0) {
  std::mt19937 rng(11);
  const World floor_in_view = TiledFloor(rng, Corridor(rng, 3000));
  World out_of_sight = floor_in_view;
  for (Eigen::Vector3d& p : out_of_sight.points) {
    if (p.z() == 0.0) p.z() = 2.6;
  }
  TrackerOptions o;
  o.max_resume_s = max_resume_s;
  o.max_resume_attitude_age_s = max_resume_attitude_age_s;
  o.max_blind_s = 0.2;
  Tracker tracker(kPhone, o);
  bool lost = false;
  AfterWalkingOff out;
  const int frames = 64;
  for (int i = 0; i < frames; ++i) {
    const double t = 0.1 * i;
    const Rigid3d pose = i < 20   ? Pose({1.0, 1.5, 1.4}, -90.0)
                         : i < 30 ? Pose({1.0, 1.5, 1.4}, -90.0 + 9.0 * (i - 19))
                                  : Pose({1.0 + 0.12 * (i - 29), 1.5, 1.4}, 0.0);
    const Fix fix = FixAt(pose);
    const std::optional<Eigen::Quaterniond> attitude =
        with_attitude ? std::optional(AttitudeOf(pose, t, rng)) : std::nullopt;
    const World& w = i < 35 ? out_of_sight : floor_in_view;
    const bool wanted = tracker.UsesFeatures(t, attitude.has_value());
    if (wanted && !tracker.initialized()) ++out.lost_frames_wanting_features;
    const TrackResult r =
        tracker.Track(See(w, pose, rng), t, GravityIn(pose), i < 20 ? &fix : nullptr, attitude);
    tracker.Maintain();
    if (r.resumed) {
      EXPECT_FALSE(r.ok) << "a resumed frame is not shown";
      EXPECT_TRUE(wanted) << "the session extracts the features of a frame that may resume";
      ++out.resumed;
      out.resumed_sigma_m = std::sqrt(r.position_covariance(0, 0) + r.position_covariance(1, 1));
    }
    if (!r.ok) {
      lost = true;
      continue;
    }
    if (!lost) continue;
    ++out.placed;
    const double error_m = (r.position_in_floor - CentreInFloor(pose)).norm();
    out.worst_m = std::max(out.worst_m, error_m);
    out.worst_deg =
        std::max(out.worst_deg, std::abs(HeadingDeg(r.cam_from_floor) - HeadingDeg(pose)));
    if (i == 40) out.error_at_40_m = error_m;
    if (i == frames - 1) out.error_at_end_m = error_m;
  }
  EXPECT_TRUE(lost) << "the steps out of sight have no length";
  for (const MapPointView& p : tracker.MaturePoints(2)) {
    out.least_point_sigma_m = std::min(out.least_point_sigma_m, p.seen_from_sigma_m);
  }
  return out;
}

TEST(VoTracker, AMapLostWithNoPointsStartsAgainFromTheAttitude) {
  const AfterWalkingOff with = WalkOffOutOfSight(true, 2.0);
  EXPECT_GE(with.placed, 27) << "of the 29 frames from the floor's coming into view on";
  EXPECT_GE(with.resumed, 1);
  EXPECT_LT(with.worst_m, 1.0) << "the 6-8 steps of 0.12 m walked while lost are not seen";
  EXPECT_LT(std::abs(with.error_at_end_m - with.error_at_40_m), 0.2)
      << "the floor's steps carry the walk on at its pace";
  EXPECT_LT(with.worst_deg, 3.0);
  EXPECT_GT(with.resumed_sigma_m, 0.5);
  EXPECT_GE(with.least_point_sigma_m, with.resumed_sigma_m)
      << "the map's points keep the resumed place's uncertainty until a fix";
  EXPECT_LT(with.least_point_sigma_m, 5.0);
  EXPECT_GE(with.lost_frames_wanting_features, 1);
  const AfterWalkingOff without = WalkOffOutOfSight(false, 2.0);
  EXPECT_EQ(without.placed, 0) << "without the attitude";
  EXPECT_EQ(without.lost_frames_wanting_features, 0)
      << "no features for a frame that cannot resume";
  const AfterWalkingOff never = WalkOffOutOfSight(true, 0.0);
  EXPECT_EQ(never.placed, 0) << "max_resume_s 0";
  EXPECT_EQ(never.lost_frames_wanting_features, 0);
  const AfterWalkingOff stale = WalkOffOutOfSight(true, 2.0, 0.05);
  EXPECT_EQ(stale.resumed, 0) << "the attitude's reference always a frame (0.1 s) or more old";
  EXPECT_EQ(stale.lost_frames_wanting_features, 0);
}

// Down the corridor to x = 2.9 m, then frames the map has none of (the corridor's points with
// new descriptors: its look changed) that move back the way the user came. The step from the
// essential matrix goes against the way walked: refused (then only a turn may bridge, about the
// motion model's centre), with max_bridge_turn_deg; taken when the limit lets it.
std::vector<double> PositionsWalkingBack(double max_bridge_turn_deg) {
  std::mt19937 rng(13);
  const World first = Corridor(rng, 2500);
  const World changed = Corridor(rng, 2500);
  TrackerOptions o;
  o.max_bridge_turn_deg = max_bridge_turn_deg;
  Tracker tracker(kPhone, o);
  const int next = WalkDownTheCorridor(tracker, first, rng, 28, 10) + 1;
  // The frame at 2.9 m sees both looks (the change happens in view).
  const Rigid3d turn = CorridorPose(next - 1);
  if (!tracker
           .Track(Both(See(first, turn, rng), See(changed, turn, rng)), (next - 1) * 0.1,
                  GravityIn(turn), nullptr)
           .ok) {
    return {};
  }
  tracker.Maintain();
  std::vector<double> xs;
  for (int j = 1; j <= 10; ++j) {
    const Rigid3d pose = CorridorPose(next - 1 - j);
    const TrackResult r =
        tracker.Track(See(changed, pose, rng), (next - 1 + j) * 0.1, GravityIn(pose), nullptr);
    tracker.Maintain();
    if (!r.ok) break;
    xs.push_back(r.position_in_floor.x());
  }
  return xs;
}

TEST(VoTracker, ABridgedStepAgainstTheWayWalkedIsRefused) {
  const std::vector<double> refused = PositionsWalkingBack(TrackerOptions{}.max_bridge_turn_deg);
  EXPECT_FALSE(refused.empty()) << "the first frames are bridged as a turn";
  EXPECT_LE(refused.size(), 6u) << "a turn is bridged for max_turn_s at most";
  for (double x : refused) EXPECT_GT(x, 2.85) << "placed behind where the map left the user";
  const std::vector<double> taken = PositionsWalkingBack(180.0);
  ASSERT_FALSE(taken.empty());
  EXPECT_LT(taken.back(), 2.8) << "with no limit the step back is taken";
}

// A frame that shows the corridor from 1 m aside of where the user can be (a bad match in a
// repetitive place, here made exact), or 0.35 m ahead of a steady walk at 1 m/s (a map's points
// ahead at too short a depth; at 10 fps beyond 0.2 m + 1 m/s x 0.1 s): the tracker does not jump
// there.
TEST(VoTracker, APoseFarFromTheMotionModelIsNotBelieved) {
  for (const Eigen::Vector3d& jump :
       {Eigen::Vector3d(0.0, -1.0, 0.0), Eigen::Vector3d(0.35, 0.0, 0.0)}) {
    std::mt19937 rng(8);
    const World w = Corridor(rng, 2500);
    Tracker tracker(kPhone, TrackerOptions{});
    int i = WalkDownTheCorridor(tracker, w, rng, 20, 10);
    const auto pose_at = CorridorPose;
    const Rigid3d jumped = CamFromFloor(pose_at(i).rotation, CentreInFloor(pose_at(i)) + jump);
    const TrackResult r = tracker.Track(See(w, jumped, rng), i * 0.1, GravityIn(jumped), nullptr);
    EXPECT_TRUE(!r.ok || (r.position_in_floor - CentreInFloor(jumped)).norm() > 0.5 * jump.norm())
        << "jump " << jump.transpose() << ": placed at " << r.position_in_floor.transpose();
    // The next true frame is tracked again.
    ++i;
    const TrackResult next =
        tracker.Track(See(w, pose_at(i), rng), i * 0.1, GravityIn(pose_at(i)), nullptr);
    ASSERT_TRUE(next.ok) << next.failure;
    EXPECT_LT((next.position_in_floor - CentreInFloor(pose_at(i))).norm(), 0.15);
  }
}

TEST(VoTracker, MapIsBounded) {
  std::mt19937 rng(5);
  const World w = Corridor(rng, 2500);
  TrackerOptions o;
  o.max_keyframes = 12;
  Tracker tracker(kPhone, o);
  for (int i = 0; i <= 250; ++i) {
    const Rigid3d pose = Pose({0.12 * i, 1.5, 1.4}, 0.0);
    const Fix fix = FixAt(pose);
    tracker.Track(See(w, pose, rng), i * 0.1, GravityIn(pose), i % 20 == 0 ? &fix : nullptr);
    tracker.Maintain();
    EXPECT_LE(static_cast<int>(tracker.keyframes()), o.max_keyframes);
  }
  EXPECT_TRUE(tracker.initialized());
  EXPECT_GT(tracker.points(), 100u) << "a map that tracks, not one waiting for points";
}

// Fixes whose tilt the gravity reading does not confirm have their height wrong too: they do not
// count for the phone's height. Without gravity readings every fix counts.
TEST(VoTracker, ThePhonesHeightIsTheFixesTheGravityReadingConfirms) {
  std::mt19937 rng(4);
  const World w = Corridor(rng, 2500);
  const Rigid3d pose = Pose({1.0, 1.5, 1.4}, 0.0);
  // A sign's pose that trades 3 degrees of tilt for 0.3 m of height.
  const Rigid3d tilted = CamFromFloor(CamFromFloorRotation(0.0, 3.0, 0.0), {1.0, 1.5, 1.7});
  for (const bool with_gravity : {true, false}) {
    Tracker tracker(kPhone, TrackerOptions{});
    EXPECT_FALSE(tracker.phone_height_m());
    for (int i = 0; i < 10; ++i) {
      const Fix fix = FixAt(i % 5 < 3 ? tilted : pose);  // 6 tilted, 4 right
      const TrackResult r = tracker.Track(See(w, pose, rng), 0.1 * i,
                                          with_gravity ? GravityIn(pose) : std::nullopt, &fix);
      ASSERT_TRUE(r.ok);
      ASSERT_EQ(r.source, PoseSource::kFix);
    }
    ASSERT_TRUE(tracker.phone_height_m());
    EXPECT_NEAR(*tracker.phone_height_m(), with_gravity ? 1.4 : 1.7, 1e-9) << with_gravity;
  }
}

// The phone's height is the median of the last floor_height_fixes confirmed fixes only.
TEST(VoTracker, ThePhonesHeightKeepsTheLastFloorHeightFixes) {
  std::mt19937 rng(5);
  const World w = Corridor(rng, 2500);
  const Rigid3d pose = Pose({1.0, 1.5, 1.4}, 0.0);
  const Rigid3d higher = Pose({1.0, 1.5, 1.7}, 0.0);
  TrackerOptions o;
  o.floor_height_fixes = 3;
  Tracker tracker(kPhone, o);
  for (int i = 0; i < 8; ++i) {
    const Fix fix = FixAt(i < 5 ? higher : pose);  // 5 high, then the last 3 right
    ASSERT_EQ(tracker.Track(See(w, pose, rng), 0.1 * i, GravityIn(pose), &fix).source,
              PoseSource::kFix);
  }
  ASSERT_TRUE(tracker.phone_height_m());
  EXPECT_NEAR(*tracker.phone_height_m(), 1.4, 1e-9);
}

TEST(VoTracker, OptionsAreChecked) {
  EXPECT_FALSE(TrackerOptions{}.Check());
  TrackerOptions o;
  o.min_tracked = 2;
  EXPECT_EQ(*o.Check(), "min_tracked must be >= 6");
  o = TrackerOptions{};
  o.max_keyframes = 3;
  EXPECT_EQ(*o.Check(), "max_keyframes must be >= local_keyframes");
  o = TrackerOptions{};
  o.max_bridge_turn_deg = 200.0;
  EXPECT_EQ(*o.Check(), "max_bridge_turn_deg must be in (0, 180]");
  o = TrackerOptions{};
  o.max_bridge_s = -1.0;
  EXPECT_EQ(*o.Check(), "max_bridge_s must be >= 0");
  o = TrackerOptions{};
  o.max_standing_turn_s = -1.0;
  EXPECT_EQ(*o.Check(), "max_standing_turn_s must be >= 0");
  o = TrackerOptions{};
  o.speed_time_constant_s = 0.0;
  EXPECT_EQ(*o.Check(), "speed_time_constant_s must be > 0");
  o = TrackerOptions{};
  o.stand_window_s = 0.0;
  EXPECT_EQ(*o.Check(), "stand_window_s must be > 0");
  o = TrackerOptions{};
  o.stand_speed_mps = -0.1;
  EXPECT_EQ(*o.Check(), "stand_speed_mps must be >= 0");
  o = TrackerOptions{};
  o.floor_step.min_points = 2;
  EXPECT_EQ(*o.Check(), "floor_step: min_points must be >= 3");
  o = TrackerOptions{};
  o.fix_bias.chi2 = 0.0;
  EXPECT_EQ(*o.Check(), "fix_bias: chi2 must be > 0");
  o = TrackerOptions{};
  o.bridge_attitude_min_inliers = 1;
  EXPECT_EQ(*o.Check(), "bridge_attitude_min_inliers must be >= 2");
  o = TrackerOptions{};
  o.max_fixes_off_map = -1;
  EXPECT_EQ(*o.Check(), "max_fixes_off_map must be >= 0");
  o = TrackerOptions{};
  o.max_blind_s = -0.5;
  EXPECT_EQ(*o.Check(), "max_blind_s must be >= 0");
  o = TrackerOptions{};
  o.max_resume_s = -1.0;
  EXPECT_EQ(*o.Check(), "max_resume_s must be >= 0");
  o = TrackerOptions{};
  o.max_resume_attitude_age_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(*o.Check(), "max_resume_attitude_age_s must be >= 0");
  o = TrackerOptions{};
  o.blind_turn_agreement_deg = 90.0;
  EXPECT_EQ(*o.Check(), "blind_turn_agreement_deg must be in [0, 45]");
  o = TrackerOptions{};
  o.bridge_attitude_agreement_deg = -1.0;
  EXPECT_EQ(*o.Check(), "bridge_attitude_agreement_deg must be in [0, 45]");
  o = TrackerOptions{};
  o.init_attitude_agreement_deg = std::nan("");
  EXPECT_EQ(*o.Check(), "init_attitude_agreement_deg must be in [0, 45]");
  o = TrackerOptions{};
  o.floor_sigma_m = -0.1;
  EXPECT_EQ(*o.Check(), "floor_sigma_m must be >= 0");
  o = TrackerOptions{};
  o.floor_min_points = 2;
  EXPECT_EQ(*o.Check(), "floor_min_points must be >= 3");
  o = TrackerOptions{};
  o.floor_band = 1.0;
  EXPECT_EQ(*o.Check(), "floor_band must be > 1");
  o = TrackerOptions{};
  o.floor_height_fixes = 0;
  EXPECT_EQ(*o.Check(), "floor_height_fixes must be >= 1");
  o = TrackerOptions{};
  o.floor_fix_max_tilt_deg = 0.0;
  EXPECT_EQ(*o.Check(), "floor_fix_max_tilt_deg must be > 0");
  o = TrackerOptions{};
  o.attitude_sigma_deg = -0.5;
  EXPECT_EQ(*o.Check(), "attitude_sigma_deg must be in [0, 45]");
  o.attitude_sigma_deg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(*o.Check(), "attitude_sigma_deg must be in [0, 45]");
  o = TrackerOptions{};
  o.attitude_drift_deg_per_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(*o.Check(), "attitude_drift_deg_per_s must be >= 0");
  o = TrackerOptions{};
  o.heading_max_sigma_deg = -1.0;
  EXPECT_EQ(*o.Check(), "heading_max_sigma_deg must be >= 0");
  o = TrackerOptions{};
  o.heading_min_correction_deg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(*o.Check(), "heading_min_correction_deg must be >= 0");
  o = TrackerOptions{};
  o.heading_reading_sigma_deg = 0.0;
  EXPECT_EQ(*o.Check(), "heading_reading_sigma_deg must be > 0");
  o = TrackerOptions{};
  o.heading_max_rate_deg_s = 0.0;
  EXPECT_EQ(*o.Check(), "heading_max_rate_deg_s must be > 0");
  o = TrackerOptions{};
  o.heading_turn_share = 1.5;
  EXPECT_EQ(*o.Check(), "heading_turn_share must be in [0, 1]");
  o = TrackerOptions{};
  o.heading_drift_deg_per_sqrt_m = -0.1;
  EXPECT_EQ(*o.Check(), "heading_drift_deg_per_sqrt_m must be >= 0");
  o = TrackerOptions{};
  o.heading_reference.fix_sigma_deg = 0.0;
  EXPECT_EQ(*o.Check(), "heading_reference: fix_sigma_deg must be > 0");
  o = TrackerOptions{};
  o.camera_height_sigma_m = -0.1;
  EXPECT_EQ(*o.Check(), "camera_height_sigma_m must be >= 0");
  o.camera_height_sigma_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(*o.Check(), "camera_height_sigma_m must be >= 0");
}

TEST(VoBundle, PullsAKeyframeToItsPriorAndRecoversPoints) {
  // Two keyframes 1 m apart see 50 points; the second starts 20 cm off, its prior is right.
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Rigid3d a = Pose({0, 0, 1.4}, 0), b = Pose({1.0, 0, 1.4}, 0);
  std::vector<Eigen::Vector3d> truth, points;
  std::vector<BundleObservation> obs;
  for (size_t i = 0; i < 50; ++i) {
    const Eigen::Vector3d p(6.0 + 2 * u(rng), 3 * u(rng), 1.4 + u(rng));
    truth.push_back(p);
    points.push_back(p + Eigen::Vector3d(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)));
    for (size_t k = 0; k < 2; ++k) {
      const Eigen::Vector3d q = (k == 0 ? a : b) * p;
      obs.push_back({k, i, q.head<2>() / q.z()});
    }
  }
  std::vector<BundleKeyframe> kfs(2);
  kfs[0].cam_from_floor = a;
  kfs[0].fixed = true;
  kfs[1].cam_from_floor = Pose({1.0, 0.2, 1.4}, 0);
  BundlePrior prior;
  prior.position_in_floor = {1.0, 0, 1.4};
  prior.position_covariance = Eigen::Matrix3d::Identity() * 0.01;
  prior.cam_from_floor_rotation = b.rotation;
  kfs[1].prior = prior;
  BundleOptions o;
  o.max_iterations = 50;
  const std::vector<double> errors = AdjustBundle(kfs, points, obs, o);
  const Eigen::Vector3d c = CentreInFloor(kfs[1].cam_from_floor);
  EXPECT_LT((c - Eigen::Vector3d(1.0, 0, 1.4)).norm(), 0.01);
  for (size_t i = 0; i < points.size(); ++i) EXPECT_LT((points[i] - truth[i]).norm(), 0.02);
  for (double e : errors) EXPECT_LT(e, 0.5);
}

TEST(VoBundle, TheFloorUnderTheCameraGivesAShrunkMapItsScale) {
  // Two keyframes 1 m apart along x, 1.4 m above the floor, see points on the floor and the
  // walls. The map is shrunk about the first keyframe (held fixed) to 0.7 of the truth, as a
  // monocular map's scale drifts: its reprojections are exact, and nothing else tells.
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Rigid3d a = Pose({0, 0, 1.4}, 0), b = Pose({1.0, 0, 1.4}, 0);
  const Eigen::Vector3d origin(0, 0, 1.4);
  const double shrink = 0.7;
  std::vector<Eigen::Vector3d> truth;
  std::vector<size_t> on_floor;
  for (size_t i = 0; i < 80; ++i) {
    if (i % 2 == 0) {
      truth.emplace_back(5.0 + 2 * u(rng), 1.2 * u(rng), 0.0);
      on_floor.push_back(i);
    } else {
      truth.emplace_back(5.0 + 3 * u(rng), i % 4 == 1 ? 1.5 : -1.5, 1.3 + u(rng));
    }
  }
  std::vector<BundleObservation> obs;
  for (size_t i = 0; i < truth.size(); ++i) {
    for (size_t k = 0; k < 2; ++k) {
      const Eigen::Vector3d q = (k == 0 ? a : b) * truth[i];
      obs.push_back({k, i, q.head<2>() / q.z()});
    }
  }
  const auto adjusted = [&](bool with_floor, double floor_sigma_m = 0.1) {
    std::vector<Eigen::Vector3d> points;
    for (const Eigen::Vector3d& p : truth) points.push_back(origin + shrink * (p - origin));
    std::vector<BundleKeyframe> kfs(2);
    kfs[0].cam_from_floor = a;
    kfs[0].fixed = true;
    kfs[1].cam_from_floor = Pose(origin + shrink * (Eigen::Vector3d(1.0, 0, 1.4) - origin), 0);
    std::vector<BundleFloorPoint> floor;
    if (with_floor) {
      for (size_t i : on_floor) floor.push_back({1, i, 1.4});
    }
    BundleOptions o;
    o.max_iterations = 50;
    o.floor_sigma_m = floor_sigma_m;
    AdjustBundle(kfs, points, obs, o, floor);
    std::vector<double> errors;
    for (size_t i = 0; i < points.size(); ++i) errors.push_back((points[i] - truth[i]).norm());
    return std::make_pair(CentreInFloor(kfs[1].cam_from_floor), errors);
  };
  // Without the floor the shrunk map is a minimum: it stays.
  const auto [shrunk_centre, shrunk_errors] = adjusted(false);
  EXPECT_NEAR(shrunk_centre.x(), shrink, 0.01);
  // A floor_sigma_m of 0 leaves the floor out, given points or not.
  EXPECT_NEAR(adjusted(true, 0.0).first.x(), shrink, 0.01);
  // With the floor 1.4 m under the second keyframe, the map comes back to its size.
  const auto [centre, errors] = adjusted(true);
  EXPECT_LT((centre - Eigen::Vector3d(1.0, 0, 1.4)).norm(), 0.02);
  for (double e : errors) EXPECT_LT(e, 0.05);
}

// A bundle the images leave free in part: keyframe 0 (held) sees the first `own` points alone;
// keyframes 1 and 2 share the others, so nothing ties that pair to keyframe 0. The pair starts
// moved by `moved` (a rigid motion of the floor frame), its points with it, so that every
// reprojection is exact. `truth` are the three keyframes' true poses.
struct FreePair {
  std::vector<BundleKeyframe> keyframes;
  std::vector<Eigen::Vector3d> points;
  std::vector<BundleObservation> observations;
};
FreePair MovedFreePair(const std::vector<Rigid3d>& truth,
                       const std::vector<Eigen::Vector3d>& points, size_t own,
                       const Rigid3d& moved) {
  FreePair out;
  for (size_t i = 0; i < points.size(); ++i) {
    for (size_t k = i < own ? 0 : 1; k < (i < own ? 1 : 3); ++k) {
      const Eigen::Vector3d q = truth[k] * points[i];
      out.observations.push_back({k, i, q.head<2>() / q.z()});
    }
    out.points.push_back(i < own ? points[i] : moved * points[i]);
  }
  out.keyframes.resize(3);
  for (size_t k = 0; k < 3; ++k) {
    out.keyframes[k].cam_from_floor = k > 0 ? truth[k] * moved.Inverse() : truth[k];
  }
  out.keyframes[0].fixed = true;
  return out;
}

TEST(VoBundle, TheAttitudesTurnBetweenKeyframesHoldsAMapTheImagesLeaveFree) {
  // Keyframe 0 (held) sees points of its own; keyframes 1 and 2 share theirs, so the images say
  // nothing of how that pair is turned against keyframe 0. It starts turned 10 degrees, points
  // and all (its reprojections exact). The phone's attitude, against a reference of another
  // heading, gives the true turn between consecutive keyframes.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<Rigid3d> truth = {Pose({0, 0, 1.4}, 0), Pose({1.0, 0, 1.4}, 20),
                                      Pose({2.0, 0.3, 1.4}, 35)};
  const Eigen::Matrix3d turned = Eigen::AngleAxisd(10.0 * M_PI / 180, Eigen::Vector3d::UnitZ())
                                     .toRotationMatrix();  // about the floor's origin
  const Eigen::Quaterniond ref_from_floor(
      Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  const auto adjusted = [&](double attitude_sigma_deg) {
    std::vector<Eigen::Vector3d> drawn;
    for (size_t i = 0; i < 60; ++i)
      drawn.emplace_back(6.0 + 2 * u(rng), 2.0 + 3 * u(rng), 1.4 + u(rng));
    FreePair b = MovedFreePair(truth, drawn, 20, Rigid3d{turned, Eigen::Vector3d::Zero()});
    for (size_t k = 0; k < 3; ++k) {
      b.keyframes[k].t_s = 0.5 * static_cast<double>(k);
      b.keyframes[k].ref_from_cam =
          ref_from_floor * Eigen::Quaterniond(truth[k].rotation.transpose());
    }
    BundleOptions o;
    o.max_iterations = 50;
    o.attitude_sigma_deg = attitude_sigma_deg;
    AdjustBundle(b.keyframes, b.points, b.observations, o);
    return Eigen::AngleAxisd(b.keyframes[1].cam_from_floor.rotation * truth[1].rotation.transpose())
               .angle() *
           180.0 / M_PI;
  };
  // Without the attitude (sigma 0: unused) the turned pair stays as it is.
  EXPECT_NEAR(adjusted(0.0), 10.0, 0.5);
  // With it, the pair comes back to the true turn.
  EXPECT_LT(adjusted(0.5), 0.5);
}

TEST(VoBundle, ThePhonesHeightHoldsAMapTheImagesLeaveFree) {
  // Keyframe 0 (held) sees points of its own; keyframes 1 and 2 share theirs, so the images say
  // nothing of where that pair is against keyframe 0. It starts 0.3 m up, points and all (its
  // reprojections exact); the phone is held 1.4 m above the floor throughout.
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<Rigid3d> truth = {Pose({0, 0, 1.4}, 0), Pose({1.0, 0, 1.4}, 5),
                                      Pose({2.0, 0.2, 1.4}, 10)};
  const Rigid3d up{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.3)};
  const auto adjusted = [&](double camera_height_sigma_m) {
    std::vector<Eigen::Vector3d> drawn;
    for (size_t i = 0; i < 60; ++i)
      drawn.emplace_back(6.0 + 2 * u(rng), 2.0 * u(rng), 1.4 + u(rng));
    FreePair b = MovedFreePair(truth, drawn, 20, up);
    for (BundleKeyframe& kf : b.keyframes) kf.camera_height_m = 1.4;
    BundleOptions o;
    o.max_iterations = 50;
    o.camera_height_sigma_m = camera_height_sigma_m;
    AdjustBundle(b.keyframes, b.points, b.observations, o);
    return CentreInFloor(b.keyframes[1].cam_from_floor).z();
  };
  // Without the prior (sigma 0: unused) the lifted pair stays where it is.
  EXPECT_NEAR(adjusted(0.0), 1.7, 0.01);
  // With it, the pair comes down to the phone's height.
  EXPECT_NEAR(adjusted(0.05), 1.4, 0.01);
}

}  // namespace
}  // namespace camnav
