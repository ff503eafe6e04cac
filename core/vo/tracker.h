// Visual odometry between fixes: a local map of 3-D points in the floor frame, tracked frame by
// frame with PnP, grown at keyframes and refined by a local bundle adjustment. Metric scale and
// the floor frame come from the fixes: the map starts from two fixed frames far enough apart
// (for a user who stands, from the last fixed frame alone), every later fix becomes a pose prior of
// a keyframe, and the bundle adjustment pulls the map to it. Built for the navigation session and,
// later, the trace mode (a recorded track).
//
// The per-frame work (`Track`) is prediction, guided matching near the predicted pixels and a
// pose refinement; the heavy work (`Maintain`: new points at keyframes, the local bundle
// adjustment, culling) runs after the frame's update is out.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/features/features.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/locate/fix.h"
#include "core/vo/fix_bias.h"
#include "core/vo/floor_step.h"
#include "core/vo/heading_reference.h"

namespace camnav {

struct TrackerOptions {
  // Guided matching: a map point's descriptor against the frame's keypoints within
  // search_radius_px of where the predicted pose projects it (the radius is for a 640 px wide
  // image and scales with the width); wide_search_factor times wider when too few are found.
  double search_radius_px = 12.0;
  double wide_search_factor = 4.0;
  int max_hamming = 80;
  double ratio = 0.9;  // best / second best candidate's distance
  // A tracked pose needs this many inliers (reprojection error under max(inlier_px, 3 sigma)).
  int min_tracked = 15;
  double inlier_px = 3.0;
  int max_pose_points = 300;  // matches used for the pose, spread over all of them
  // The map starts from two fixed frames at least this far apart (and at most init_window_s
  // apart), with at least min_init_points triangulated between them. The second frame's pose
  // relative to the first comes from the images (the essential matrix, on at least
  // min_init_points matches), the step's length from the fixes' baseline along it: fixes jitter
  // by as much as such a baseline, and a map triangulated between their own poses bends with it.
  double init_baseline_m = 0.3;
  double init_window_s = 4.0;
  int min_init_points = 40;
  // With the attitude on both frames, an essential matrix that turns more than this away from
  // the attitude's turn between them takes the attitude's turn, and the direction of the step
  // given it (walking forward it can trade rotation for translation), if that still explains
  // min_init_points matches. 0: the images' always.
  double init_attitude_agreement_deg = 1.0;
  // A fix that restarts the map (the track disagreed with it, or could not place the frame) while
  // the user walks, with no fix on the next frame: the map starts from that fixed frame alone, as
  // for a user who stands, its steps at the walking speed the track had. Such a map is
  // provisional: a later fix at least init_baseline_m from the fixed frame its start waited with,
  // within init_window_s, starts the map again from the two. Without it, a walk whose fixes end
  // there is lost until the next fix (door to reception, walks suite, seed 1: lost on 69 of its
  // 148 frames; docs/walk-evaluation.md).
  bool walking_restart_from_one_fix = true;
  // A new point needs this much parallax between its two views and a reprojection error under
  // max_point_error_px in both.
  double min_parallax_deg = 0.5;
  double max_point_error_px = 2.5;
  double max_point_depth_m = 40.0;
  // Keyframes: when the camera moved this far or turned this much since the last keyframe, or
  // tracks fewer than keyframe_tracked_share of the points the last keyframe saw.
  double keyframe_translation_m = 0.5;
  double keyframe_rotation_deg = 10.0;
  double keyframe_tracked_share = 0.6;
  // A fixed frame becomes a keyframe (its fix a pose prior) when the last fixed keyframe is at
  // least this old.
  double fix_keyframe_interval_s = 0.5;
  // Bundle adjustment over the last local_keyframes keyframes and the points they see. 15
  // rather than 10: at 0.5 m a keyframe that is 7 m of walk, and the map's scale and heading
  // between fixes hold over it (at 632b6d9, with the walking speed's mean: drift median 2.95 /
  // 3.60 / 3.09 % on the walks suite's three renderings, against 3.6 / 3.8 / 3.5 % over 10; 12,
  // 16, 17 and 20 came between on seed 1; docs/walk-evaluation.md).
  int local_keyframes = 15;
  int ba_iterations = 10;
  double ba_huber_px = 2.0;
  // The floor gives the map its scale between fixes, as it does for a car's monocular odometry:
  // a map's scale drifts (after a quick turn, points triangulated short make the steps short,
  // and the map made from those steps is as short), and the floor then rises towards the
  // camera. In the local bundle adjustment, each local keyframe's floor points (the largest
  // group of the points it sees at least floor_step.min_below_horizon_deg below the horizon at
  // one height below it, within floor_step.height_tolerance; at least floor_min_points of them
  // and floor_step.min_share of those within floor_band times the phone's height either way)
  // lie the phone's height below its camera, to within floor_sigma_m (0: not used). The
  // phone's height is the median of the camera heights of the last floor_height_fixes frames
  // placed by a fix (once fused with the track), of those whose camera's down is within
  // floor_fix_max_tilt_deg of the phone's gravity reading (all when there is none): a sign's
  // pose trades tilt for height, so a fix whose tilt the reading does not confirm has its
  // height wrong too.
  double floor_sigma_m = 0.1;
  int floor_min_points = 8;
  double floor_band = 1.5;
  int floor_height_fixes = 200;
  double floor_fix_max_tilt_deg = 1.0;
  // The prior of a fix on its keyframe: the fix's covariance, but at least this (fixes report
  // less than their real error at distance); the rotation to within prior_rotation_deg.
  double min_fix_sigma_m = 0.10;
  double prior_rotation_deg = 3.0;
  // Drift the track is assumed to gather per metre walked since the last fix (1 sigma, share of
  // the distance): it weighs a new fix against the tracked position.
  double drift_per_m = 0.03;
  // A run of agreeing fixes that keep pulling the track the same way (core/vo/fix_bias.h): the
  // track's bias, their mean innovation, is added to its covariance before the next update.
  // Without it, a track whose map follows a passer-by ended up 0.5 m behind fixes that were
  // each within 0.1 m of the truth (docs/walk-evaluation.md). window_s 0: off.
  FixBiasOptions fix_bias;
  // A fix farther from the tracked position than this and than 3 sigma of its own and the
  // track's uncertainty disagrees and is not used; two disagreeing fixes in a row that agree
  // with each other restart the map from them. An agreeing fix moves the map (a rigid
  // correction) to the fused pose.
  double max_fix_disagreement_m = 0.75;
  // A fix on a frame the map cannot place is the frame's pose and the map is kept, for at most
  // max_fixes_off_map such frames in a row; the next one starts the map again from its fix. A
  // young map built between jittering fixes loses a frame now and then (its pose off the motion
  // model's): starting again on each left a map only a few frames old when the fixes ended
  // (docs/walk-evaluation.md). 0: start again on the first. A fix there farther from the
  // motion model's guess than max_fix_disagreement_m + max_speed_mps x dt + 3 sigma is a stray,
  // as one that disagrees on a tracked frame.
  int max_fixes_off_map = 1;
  // A tracked pose farther than max_prediction_error_m + max_velocity_error_mps * dt from where
  // the motion model expected it is refused: the motion model's velocity may be this far off
  // (m/s) over the time since the last pose. A map that puts the user 0.3-0.4 m ahead of a
  // steady walk from one frame to the next (points ahead triangulated at too short a depth) is
  // wrong, not the walk: 2 m/s let such jumps through at 10 fps (docs/walk-evaluation.md
  // has the values measured).
  double max_prediction_error_m = 0.2;
  double max_velocity_error_mps = 1.0;
  // The motion model's speed is capped at this (a person walking fast). The walking speed that
  // bridged steps are scaled with is smoothed over about speed_time_constant_s (the plain
  // mean of the steps measured until the map has that much of them).
  double max_speed_mps = 2.0;
  double speed_time_constant_s = 1.0;
  // Bridging what the map does not show (a quick turn, a corner into an unmapped corridor):
  // when PnP fails, the motion from the previous frame's matches. With bridge_min_parallax_deg
  // of parallax left by the best pure rotation (on a tenth of the matches: a step forward
  // shows it on the near points only), the essential matrix's rotation and direction of
  // travel (RANSAC at bridge_ransac_px), the step as long as the walking speed makes it
  // (at most max_bridge_turn_deg off the direction walked so far); such frames make keyframes
  // and grow the map again, for at most max_bridge_s. Without that parallax, the rotation alone
  // (matches within turn_inlier_deg of a pure rotation) about the motion model's centre, for at
  // most max_turn_s and without keyframes. A bridged position is worth bridge_position_sigma_m.
  // A user whose net speed over the last stand_window_s is under stand_speed_mps stands. A bridge
  // that begins with the user standing follows their turn for max_standing_turn_s, lets their first
  // step go any way, and takes its steps' length from the floor under the phone (floor_step,
  // core/vo/floor_step.h; a step of no known length is not taken, except that a user who stood
  // and whose attitude turns as the images do is taken to turn where they stand: a fast turn's
  // blur, and the attitude's lag, show a step that is not there). Steps the floor measured set
  // the walking speed as placed frames do. A user located where they
  // stand, turning away before a second fix far enough from the first, gets a map started from
  // the last fixed frame alone, grown by the bridged steps once they walk.
  double bridge_min_parallax_deg = 0.3;
  double bridge_ransac_px = 1.5;
  double max_bridge_turn_deg = 100.0;
  // 3 s rather than 2: lobby to meeting room (walks suite, seed 1), lost when its bridge ended
  // at 2 s, arrives, and 32 of the suite's 36 walks arrive instead of 31
  // (docs/walk-evaluation.md). A standing user's turn keeps its own limit, max_standing_turn_s.
  double max_bridge_s = 3.0;
  double max_standing_turn_s = 2.0;
  double turn_inlier_deg = 1.0;
  double max_turn_s = 0.5;
  double bridge_position_sigma_m = 0.3;
  // With the phone's attitude, a bridged frame with too few matches for the images' own motion
  // (min_tracked: a blurred turn) takes the attitude's change since the last placed frame for its
  // rotation, with the step's direction given it from bridge_attitude_min_inliers matches (two
  // define it), else as a turn (with no matches at all). Only there: over a frame the attitude's
  // noise is larger than the motion model's error, and predicting with it made the walks worse.
  int bridge_attitude_min_inliers = 8;
  // With the attitude, a bridged step whose essential matrix turns more than this away from the
  // attitude's turn takes the attitude's turn and the direction given it (walking forward, the
  // essential matrix can trade rotation for translation). 0: the images' rotation always.
  double bridge_attitude_agreement_deg = 3.0;
  // A frame that shows almost nothing (fewer than bridge_attitude_min_inliers matches: a plain
  // wall close by, the lens covered) is carried by the attitude's rotation along the motion
  // model for at most max_blind_s of the bridge, also for a walking user, while the motion model
  // has the user's velocity (measured since the last frame that was not placed: a turn's guessed
  // centre after a lost frame carries none) or the user stands; that time does not
  // count against max_turn_s or max_bridge_s, so the first frames that show the scene again are
  // bridged from there and grow the map. So is a frame whose matches show no step and the
  // attitude's turn (within blind_turn_agreement_deg) while the motion model has the velocity: a
  // passer-by filling the view moves with the user. Carried frames step at the smoothed walking
  // speed (which a map restarted by a fix keeps) along the motion model's direction, unless the
  // user stands.
  double max_blind_s = 3.0;
  double blind_turn_agreement_deg = 3.0;
  // A bridge that ends with no map points to come back to (a user who walks off where the map
  // has none, out of every camera's view) loses the map. With the phone's attitude, a frame up to
  // max_resume_s after the last placed one starts it again: where the user was last placed
  // (stepped on at their walking speed the way the phone faces), turned by the attitude's change
  // since the last frame a fix or the map placed (at most max_resume_attitude_age_s before: the
  // bridge's own turn drifts). That frame is not shown; the next ones are bridged from it, their
  // steps measured from the floor (one of no known length loses the map again, and a later frame
  // may start it again, within max_resume_s of the same last placed frame). Its position is
  // worth bridge_position_sigma_m + max_speed_mps x the time since, and the track keeps that
  // uncertainty until the next fix. 0: the map stays lost until a fix.
  double max_resume_s = 1.0;
  double max_resume_attitude_age_s = 30.0;
  FloorStepOptions floor_step;
  double stand_window_s = 1.0;
  double stand_speed_mps = 0.2;
  // With the phone's attitude, the local bundle adjustment can hold each pair of consecutive
  // keyframes' relative rotation to the attitude's turn between them, to within
  // attitude_sigma_deg + attitude_drift_deg_per_s x the time between them (a gyroscope drifts
  // slowly, the images' rotation over a bridge far more). 0: unused, the default: at 0.5 degrees
  // the walks were not better (docs/walk-evaluation.md).
  double attitude_sigma_deg = 0.0;
  double attitude_drift_deg_per_s = 0.5;
  // With the phone's attitude, the fixes tie its heading to the floor (HeadingReference: each
  // fix's heading against the attitude's at the same frame, fitted as a line in time), and a
  // bridged frame's heading is held to it. A bridge chains the images' rotation from frame to
  // frame, and over a fast blurred turn that gathers degrees (2.3 over a standing user's half
  // turn on the walks suite, kept by the map started after it); the attitude's heading drifts
  // only with time. The track's heading is worth heading_drift_deg_per_sqrt_m (1 sigma) since
  // the last fix, and each bridged frame adds heading_turn_share of its turn (1 sigma, from frame
  // to frame independently); the attitude's is worth its prediction's uncertainty and
  // heading_reading_sigma_deg. A bridged frame whose attitude turns slower than
  // heading_max_rate_deg_s (the reading lags the frame by up to tens of milliseconds) and is more
  // than heading_min_correction_deg off the attitude's heading is turned about its centre by the
  // Kalman share of the difference; a prediction more uncertain than heading_max_sigma_deg is not
  // used. The map is left as it is (its heading is not the bridge's). With
  // heading_standing_bridges_only, only a bridge that began with the user standing (their turn
  // where they stand, and the first steps after it) is held: held in every bridge, the walks'
  // drift medians were 3.13 / 2.77 / 2.76 %, door to reception (seed 2) was lost after a map a
  // fix restarted, and meeting room to reception (seed 1) ended 9 m off at the 95th percentile;
  // held after standing only, 2.35 / 2.42 / 2.74 % with every walk arriving (2.90 / 3.58 /
  // 2.83 % unheld; docs/walk-evaluation.md). 0 (heading_max_sigma_deg): unused.
  HeadingReferenceOptions heading_reference;
  double heading_max_sigma_deg = 3.0;
  bool heading_standing_bridges_only = true;
  double heading_min_correction_deg = 1.0;
  double heading_reading_sigma_deg = 0.3;
  double heading_max_rate_deg_s = 30.0;
  double heading_drift_deg_per_sqrt_m = 0.3;
  double heading_turn_share = 0.02;
  // A user holds the phone at about one height while they walk: in the local bundle adjustment,
  // each keyframe's camera can be held at the phone's height (above) to within
  // camera_height_sigma_m (a Huber loss at 2 sigma). 0: unused, the default
  // (docs/walk-evaluation.md has what it gave).
  double camera_height_sigma_m = 0.0;
  // Relocalization when tracking fails: the frame against this many of the most recent
  // keyframes' map points (PnP RANSAC), needing reloc_min_inliers.
  int reloc_keyframes = 4;
  int reloc_min_inliers = 30;
  // Bounds of one session's map: the oldest keyframes (and points only they saw) go beyond.
  int max_keyframes = 40;
  // Gravity readings as a prior on the tilt (as PoseRefineOptions).
  PoseRefineOptions refine;

  TrackerOptions() { refine.max_iterations = 10; }
  std::optional<std::string> Check() const;
};

// Where the pose of a tracked frame came from.
enum class PoseSource { kNone, kFix, kTracked, kRelocalized };
const char* PoseSourceName(PoseSource source);  // none, fix, vo, relocalized

struct TrackResult {
  bool ok = false;
  PoseSource source = PoseSource::kNone;
  // Why there is no pose (when !ok): NOT_INITIALIZED (no map yet and no fix), TRACKING_LOST.
  std::string failure;
  size_t floor = 0;  // the floor of the fixes the map comes from
  Rigid3d cam_from_floor;
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();
  Eigen::Matrix3d position_covariance = Eigen::Matrix3d::Zero();  // m^2
  int tracked = 0;        // map points matched in this frame (inliers)
  bool keyframe = false;  // this frame became a keyframe
  bool bridged = false;   // placed by the motion from the previous frame, not the map
  // A lost map started again from this frame by the attitude (max_resume_s). The frame itself
  // is not placed (ok false, TRACKING_LOST): the next ones are, from it, once the floor measures
  // their steps.
  bool resumed = false;
  bool map_restarted = false;  // a fix restarted the map
  // The fix disagreed with the track and was not used: a second one in a row that agrees with it
  // restarts the map (max_fix_disagreement_m), so the next frame should be located.
  bool fix_disagreed = false;
  // The fix was fused with the track's covariance widened by its bias (TrackerOptions::fix_bias).
  bool fix_bias = false;
  double distance_since_fix_m = 0.0;
  double track_ms = 0.0;
};

// A map point for the semantic map: where it is, and the keyframe it was made in (its camera
// centre, capture time, and the point's pixel there).
struct MapPointView {
  int64_t id = 0;  // unique within the tracker's life, also across map restarts
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();
  Eigen::Vector3d seen_from_in_floor = Eigen::Vector3d::Zero();
  double seen_t_s = 0.0;
  Eigen::Vector2d seen_pixel = Eigen::Vector2d::Zero();
  int observations = 0;  // keyframes that see it
  // How well its depth is known: one pixel's worth of error (at the camera's focal length) over
  // the widest parallax between the keyframe it was made in and the keyframes that see it (a
  // point seen along one ray has an unknown depth: infinity).
  double depth_sigma_m = 0.0;
  // How well the keyframe it was made in was placed: the track's horizontal position
  // uncertainty there (1 sigma, as TrackResult::position_covariance gives it).
  double seen_from_sigma_m = 0.0;
  // How far the fixes' corrections since (the map moves with each, turned about the camera the
  // fix placed) have moved that keyframe's camera horizontally from where the track placed it.
  // A fix that turns the map by a few degrees moves a keyframe 20 m behind by a metre or more,
  // and its points with it.
  double seen_from_shift_m = 0.0;
};

struct MaintenanceStats {
  int new_points = 0;
  int culled_points = 0;
  int ba_keyframes = 0;
  int ba_points = 0;
  double ms = 0.0;
};

class Tracker {
 public:
  Tracker(const Intrinsics& intrinsics, TrackerOptions options);
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;

  // One frame: its features (binary descriptors), capture time, gravity reading (the camera's
  // axes, m/s^2), the fix it got, if any (only accepted fixes), and the phone's attitude, if it
  // sends one (ref_from_cam: its orientation against a reference fixed for the session, of any
  // heading, as a gyroscope's game rotation vector; only its change from frame to frame is used).
  TrackResult Track(const Features& features, double t_s,
                    const std::optional<Eigen::Vector3d>& gravity_in_cam, const Fix* fix,
                    const std::optional<Eigen::Quaterniond>& ref_from_cam = std::nullopt);

  // New points at the keyframes added since the last call, the local bundle adjustment and
  // culling. Cheap when there is nothing to do. When the adjustment moves the newest keyframe
  // and it holds a fix's prior, the motion model moves with it.
  bool NeedsMaintenance() const;
  MaintenanceStats Maintain();

  bool initialized() const;
  // Whether a frame at `t_s` without a fix can use its features: there is a map to track, or a
  // lost one that the frame, `with_attitude` (it comes with the phone's attitude), may start
  // again (TrackerOptions::max_resume_s).
  bool UsesFeatures(double t_s, bool with_attitude) const;
  size_t keyframes() const;
  size_t points() const;
  // The height the user holds the phone at: the median of the last fixes' camera heights (of
  // those whose tilt the gravity reading confirms); none before the first such fix.
  std::optional<double> phone_height_m() const;
  // The map's points seen by at least `min_observations` keyframes (in the floor of the last
  // TrackResult), each with its depth_sigma_m (from every keyframe's observations: a pass over
  // the map, as Maintain's; not for the per-frame path).
  std::vector<MapPointView> MaturePoints(int min_observations = 3) const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace camnav
