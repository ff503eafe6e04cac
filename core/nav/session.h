// One user's navigation session: phone frames in, one NavUpdate out per frame. The daemon's
// WebSocket sessions and `camnav replay` both run this, so that what a user sees live is what
// replay shows offline.
//
// States (docs/interfaces.md): locating until the first fix; tracking while the position is
// known; lost when it no longer is; arrived within GuidanceOptions::arrive_m of the destination.
// Between fixes visual odometry (core/vo) tracks the phone from the fixes' map; when neither a
// fix nor the odometry places a frame, the last position is held for SessionOptions::hold_s.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/locate/camera_frame.h"
#include "core/locate/fix.h"
#include "core/route/guide.h"
#include "core/route/route.h"
#include "core/semantic/semantic_map.h"
#include "core/vo/dead_reckoning.h"
#include "core/vo/tracker.h"

namespace camnav {

enum class NavState { kLocating, kTracking, kLost, kArrived };
const char* NavStateName(NavState state);  // locating, tracking, lost, arrived

struct SessionOptions {
  LocateMethod method = LocateMethod::kAuto;
  LocateOptions locate;
  RouteOptions route;
  GuidanceOptions guidance;
  TrackerOptions tracker;
  // Visual odometry between fixes; off, the position is the last fix's for hold_s.
  bool odometry = true;
  // Phone frames are often of plain walls, or blurred by a turn: when the localization's
  // features are fewer than this, the odometry gets the frame's features again at lower BRISK
  // thresholds (FeatureOptions::min_features; the localization keeps its own, which low
  // thresholds would fill with weak matches). 0: off.
  int odometry_min_features = 400;
  // While the odometry tracks the phone against its map, a frame is located only against the
  // cameras that see a POI the phone's last pose could see (in front of the phone, its centre
  // within the image widened by poi_view_margin on each side, no wall between, at most
  // poi_view_range_m away, the phone before its face), and against all of them every
  // locate_interval_s; frames with no such POI are placed by the map alone and cost only its
  // features and tracking. All cameras on every frame while the session is locating, lost, or
  // bridging a gap of its map. locate_interval_s 0: all cameras on every frame.
  double locate_interval_s = 1.0;
  double poi_view_margin = 0.25;
  double poi_view_range_m = 25.0;
  // When neither a fix nor the odometry places a frame, the last position is held this long;
  // then the user is lost.
  double hold_s = 1.0;
  // Dead reckoning by the phone's steps (with its pedometer's count and its attitude;
  // core/vo/dead_reckoning.h). A frame the odometry places without a fix, farther from the
  // steps' position than steps_within_sigmas x the two's uncertainty together, is pulled towards
  // it by 1 - exp(-steps_pull_per_s x the time since the last frame) of the gap beyond that: the
  // images tell the user's way better than the steps, until they go wrong (a passer-by walking
  // along taken for the scene, a plain wall, a blurred turn). Beyond steps_jump_sigmas the
  // odometry has gone wrong: all of that gap at once (0: never). The pulls add up to an offset
  // on the positions shown until the next fix; the odometry's map stays as the images and the
  // fixes put it (its points' labels too). A frame
  // that neither a fix nor the odometry places is placed by the steps (source "steps"), while
  // they are known to steps_max_sigma_m: by the way they went since the last fix
  // (DeadReckoning::SigmaM), or on from the last frame that was placed by the way they went since
  // then (that frame's uncertainty and DeadReckoning::SigmaSinceM, the latter at most
  // steps_max_sigma_m), whichever is the more certain. With steps_once_measured, the steps
  // neither pull nor place a frame until the user's step length is measured: a pedometer that
  // misses steps, or counts none, must not hold a walking user back (a measured length is its
  // count's, whatever it misses). The fixes measure it. With steps_measured_by_map, so do the
  // frames the odometry's map tracks (its scale is the fixes'), for the steps to carry the user
  // where the map loses them: a user located where they stand who walks off, out of the
  // cameras' view, into a corridor the map has no points in (meeting room to reception on the
  // walks suite, seed 1: carried 3.5 s to the next fix, where it was lost). A length the map
  // alone measured does not pull the odometry: that would pull it by its own scale (with the
  // map's and the fixes' samples averaged and the steps carrying on from the last placed frame
  // alone, the walks suite's drift medians were 3.18 / 2.78 / 2.86 % with such pulls, 2.54 /
  // 2.56 / 2.84 % without). On by default (a phone
  // that sends no steps is tracked as without): over the walks suite the steps bring more walks
  // to their destination, the drift about the same (docs/walk-evaluation.md).
  bool use_steps = true;
  bool steps_once_measured = true;
  bool steps_measured_by_map = true;
  DeadReckoningOptions steps;
  double steps_pull_per_s = 0.3;
  double steps_within_sigmas = 1.0;
  double steps_jump_sigmas = 3.0;
  double steps_max_sigma_m = 1.0;
  // The semantic map: the odometry's points seen by this many keyframes, labelled by area.
  SemanticMapOptions semantic;
  int semantic_min_observations = 3;

  std::optional<std::string> Check() const;
};

// What a phone sends with one frame.
struct PhoneFrame {
  double t_s = 0.0;  // capture time, seconds (any origin, increasing)
  cv::Mat image;     // BGR or grey, of the session's intrinsics' size
  std::optional<Eigen::Vector3d> gravity_in_phone;  // m/s^2, the phone camera's axes
  // The phone's attitude, a unit quaternion [w, x, y, z] turning the phone camera's axes into a
  // reference fixed for the session (of any heading, as a gyroscope's game rotation vector).
  std::optional<Eigen::Vector4d> attitude;
  // The phone's pedometer: the steps it counted (any origin; only the change counts).
  std::optional<double> steps;
};

struct NavUpdate {
  int64_t frame = 0;  // the session's count of processed frames, from 0
  double t_s = 0.0;
  NavState state = NavState::kLocating;
  // Known while tracking or arrived.
  std::optional<size_t> floor;
  std::optional<Eigen::Vector2d> position;  // the phone on the floor, metres
  std::optional<double> heading_deg;
  std::optional<size_t> area;
  double position_sigma_m = 0.0;  // 1 sigma of the position on the floor
  double since_fix_s = 0.0;       // time since the last fix
  // Where the position comes from: "fix", "vo" (tracked since a fix), "relocalized" (tracking
  // found again against the session's own map), "steps" (carried by the phone's steps from the
  // last fix or the last placed frame, SessionOptions::steps), "held" (the last position, nothing
  // placed this frame); empty while there is none.
  std::string source;
  int tracked_points = 0;  // map points the odometry matched in this frame
  // The cameras this frame was located against: all of those with a frame, but while the map
  // tracks the phone only those that see a POI its last pose could see (and all again every
  // locate_interval_s).
  int cameras_tried = 0;

  // This frame's localization, when it was tried.
  std::optional<Fix> fix;
  // Guidance, when a destination is set and the position is known.
  std::optional<Guidance> guidance;
  std::vector<Eigen::Vector2d> route;  // the remaining route on the floor, from the user
  double features_ms = 0.0;            // the phone frame's features
  double locate_ms = 0.0;              // matching, pose, checks
  double track_ms = 0.0;               // the odometry's per-frame work
};

// Per camera of the building, whether a POI it sees could be in the view of a phone at
// `cam_from_floor` on `floor`: the POI in front of the phone, its centre within the image widened
// by `margin` (a share of its width and height) on each side, at most `range_m` away, no wall
// between, and the phone before the POI's face when it has a plane.
std::vector<bool> CamerasWithPoisInView(const Building& building, const Intrinsics& phone,
                                        size_t floor, const Rigid3d& cam_from_floor, double margin,
                                        double range_m);

// Whether the map itself placed a frame well enough that the next one need only try the cameras
// with a POI in its view (for SessionOptions::locate_interval_s): placed by the map (not bridged,
// not relocalized, not by a fix alone) on at least `min_tracked` points, with no fix disagreeing.
// A disagreeing fix needs a second one in a row to restart a wrong map: the next frame tries
// every camera.
bool MapTracked(const TrackResult& result, int min_tracked, bool map_initialized);

class Session {
 public:
  // `graph` must be the building's (shared by all sessions of one building version).
  Session(std::shared_ptr<const Building> building, std::shared_ptr<const RouteGraph> graph,
          const Intrinsics& phone, SessionOptions options);

  // A destination by landmark id, area id or name (FindDestination). An error naming the
  // closest names when nothing matches; the previous destination is then kept.
  std::optional<std::string> SetDestination(std::string_view query);
  std::optional<size_t> destination() const { return destination_; }

  // `cameras` are the cameras' current frames (what each offers, PrepareCameraFrame). A frame of
  // the wrong size is refused as BAD_INPUT in the update's fix; the session goes on.
  NavUpdate Process(const PhoneFrame& frame, const FrameRefs& cameras);

  // The odometry's heavier work (new map points, local bundle adjustment), to run after each
  // update is out, before the next frame; cheap when there is nothing to do. The semantic map
  // takes the refined points.
  MaintenanceStats Maintain();
  const Tracker& tracker() const { return tracker_; }
  // Every point this session's odometry mapped (kept after the tracker forgets them), labelled.
  const SemanticMap& semantic_map() const { return semantic_; }

  const Building& building() const { return *building_; }
  const Intrinsics& intrinsics() const { return phone_; }
  int64_t frames() const { return frames_; }

 private:
  void AddGuidance(NavUpdate& update);
  // The steps' dead reckoning after the odometry's frame (SessionOptions::steps).
  void PullTowardsSteps(double t_s, const std::optional<Eigen::Quaterniond>& ref_from_cam,
                        TrackResult& tr, NavUpdate& update);

  std::shared_ptr<const Building> building_;
  std::shared_ptr<const RouteGraph> graph_;
  Intrinsics phone_;
  SessionOptions options_;
  std::optional<size_t> destination_;
  std::unique_ptr<Guide> guide_;
  int64_t frames_ = 0;
  bool arrived_ = false;
  Tracker tracker_;
  DeadReckoning steps_;
  // What the steps moved the odometry's track by since the last fix (SessionOptions::steps_*).
  Eigen::Vector2d steps_offset_in_floor_ = Eigen::Vector2d::Zero();
  SemanticMap semantic_;
  // The last known pose, where it came from, and the last fix's time.
  struct Known {
    size_t floor = 0;
    Rigid3d cam_from_floor;
    Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();
    Eigen::Matrix3d position_covariance = Eigen::Matrix3d::Zero();
    double t_s = 0.0;
  };
  std::optional<Known> known_;
  // The last frame the odometry or a fix placed, as the steps carry on from it: its position
  // (as shown), its uncertainty, and the steps' position and distance walked then.
  struct StepsFrom {
    Eigen::Vector2d position_in_floor;
    double sigma_m = 0.0;  // along each axis of the floor, as the steps' own (SigmaM)
    Eigen::Vector2d by_steps;
    double carried_m = 0.0;
  };
  std::optional<StepsFrom> steps_from_;
  std::optional<double> last_fix_t_s_;
  // Whether the map tracked the last frame (then the cameras wait for locate_interval_s), and
  // when all of them were last tried.
  bool map_tracks_ = false;
  std::optional<double> last_locate_t_s_;
  std::optional<double> last_frame_t_s_;
};

}  // namespace camnav
