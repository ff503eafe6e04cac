#include "core/vo/tracker.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <limits>
#include <unordered_map>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

#include "core/geometry/median.h"
#include "core/geometry/two_view.h"
#include "core/locate/pose_refine.h"
#include "core/place/vocabulary.h"
#include "core/vo/bundle.h"
#include "core/vo/floor_step.h"

namespace camnav {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The floor's down (-z) in the camera's axes.
Eigen::Vector3d DownInCam(const Rigid3d& cam_from_floor) {
  return cam_from_floor.rotation * Eigen::Vector3d(0, 0, -1);
}

struct MapPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // The keyframe it was made in: its camera centre, capture time and the point's pixel there.
  Eigen::Vector3d seen_from = Eigen::Vector3d::Zero();
  // Where the track placed that camera when it made the keyframe (neither moved by the bundle
  // adjustment nor with the map since).
  Eigen::Vector3d tracked_from = Eigen::Vector3d::Zero();
  double seen_t_s = 0.0;
  Eigen::Vector2d seen_pixel = Eigen::Vector2d::Zero();
  double seen_from_sigma_m = 0.0;  // that keyframe's position_sigma_m
  cv::Mat descriptor;              // one row: the latest keyframe's observation
  int observations = 0;
  int projected = 0;  // times it fell inside a tracked frame
  int found = 0;      // times it was matched there
};

struct Keyframe {
  double t_s = 0.0;
  Rigid3d cam_from_floor;
  Features features;
  std::vector<Eigen::Vector3d> rays;  // of the keypoints, undistorted, z = 1
  std::vector<int64_t> point_of;      // per keypoint: its map point, or -1
  std::optional<Eigen::Vector3d> down_in_cam;
  std::optional<Eigen::Quaterniond> ref_from_cam;  // the phone's attitude, when it sends one
  std::optional<BundlePrior> prior;
  bool grown = false;             // new points made with the keyframes before it
  int tracked = 0;                // map points it saw when it was made
  double position_sigma_m = 0.0;  // the track's horizontal uncertainty there (1 sigma)
  // Its camera centre where the track placed it (kept as made: MapPoint::tracked_from).
  Eigen::Vector3d tracked_centre = Eigen::Vector3d::Zero();

  // Where the track places it, before anything moves it.
  void PlaceAt(const Rigid3d& pose) {
    cam_from_floor = pose;
    tracked_centre = CentreInFloor(pose);
  }
};

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() / kDeg;
}

// The camera without its distortion, and the pixel of an undistorted ray in it: matches are
// handed to the two-view solvers in such pixels.
Intrinsics Pinhole(const Intrinsics& k) {
  Intrinsics pinhole = k;
  pinhole.distortion = {};
  return pinhole;
}
Eigen::Vector2d PinholePixel(const Intrinsics& k, const Eigen::Vector3d& ray) {
  return {k.fx * ray.x() / ray.z() + k.cx, k.fy * ray.y() / ray.z() + k.cy};
}

// a * exp(w * log(a^T b)): from rotation a towards b by the share w.
Eigen::Matrix3d Slerp(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double w) {
  const Eigen::AngleAxisd d(a.transpose() * b);
  return a * Eigen::AngleAxisd(d.angle() * w, d.axis()).toRotationMatrix();
}

// Keypoints by grid cell, for searches around a pixel.
class KeypointGrid {
 public:
  KeypointGrid(const Features& f, int width, int height, double cell)
      : cell_(cell),
        cols_(std::max(1, static_cast<int>(std::ceil(width / cell)))),
        rows_(std::max(1, static_cast<int>(std::ceil(height / cell)))),
        cells_(static_cast<size_t>(cols_ * rows_)) {
    for (size_t i = 0; i < f.keypoints.size(); ++i) {
      const cv::Point2f& p = f.keypoints[i].pt;
      cells_[Index(Col(static_cast<double>(p.x)), Row(static_cast<double>(p.y)))].push_back(
          static_cast<int>(i));
    }
  }
  template <typename F>
  void ForEachNear(const Eigen::Vector2d& p, double radius, F&& f) const {
    const int c0 = Col(p.x() - radius), c1 = Col(p.x() + radius);
    const int r0 = Row(p.y() - radius), r1 = Row(p.y() + radius);
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) {
        for (int i : cells_[Index(c, r)]) f(i);
      }
    }
  }

 private:
  int Col(double x) const { return std::clamp(static_cast<int>(x / cell_), 0, cols_ - 1); }
  int Row(double y) const { return std::clamp(static_cast<int>(y / cell_), 0, rows_ - 1); }
  size_t Index(int c, int r) const { return static_cast<size_t>(r * cols_ + c); }
  double cell_;
  int cols_, rows_;
  std::vector<std::vector<int>> cells_;
};

struct PointMatch {
  int keypoint = 0;
  int64_t point = 0;
};

struct PoseEstimate {
  bool ok = false;
  Rigid3d cam_from_floor;
  Eigen::Matrix3d position_covariance = Eigen::Matrix3d::Zero();
  std::vector<PointMatch> inliers;
};

}  // namespace

const char* PoseSourceName(PoseSource source) {
  switch (source) {
    case PoseSource::kNone:
      return "none";
    case PoseSource::kFix:
      return "fix";
    case PoseSource::kTracked:
      return "vo";
    case PoseSource::kRelocalized:
      return "relocalized";
  }
  return "none";
}

std::optional<std::string> TrackerOptions::Check() const {
  if (!(search_radius_px > 0)) return "search_radius_px must be > 0";
  if (!(wide_search_factor >= 1)) return "wide_search_factor must be >= 1";
  if (max_hamming < 1) return "max_hamming must be >= 1";
  if (!(ratio > 0 && ratio <= 1)) return "ratio must be in (0, 1]";
  if (min_tracked < 6) return "min_tracked must be >= 6";
  if (!(inlier_px > 0)) return "inlier_px must be > 0";
  if (max_pose_points < min_tracked) return "max_pose_points must be >= min_tracked";
  if (!(init_baseline_m > 0)) return "init_baseline_m must be > 0";
  if (!(init_window_s > 0)) return "init_window_s must be > 0";
  if (min_init_points < 6) return "min_init_points must be >= 6";
  if (!(min_parallax_deg >= 0 && min_parallax_deg < 90))
    return "min_parallax_deg must be in [0, 90)";
  if (!(max_point_error_px > 0)) return "max_point_error_px must be > 0";
  if (!(max_point_depth_m > 0)) return "max_point_depth_m must be > 0";
  if (!(keyframe_translation_m > 0)) return "keyframe_translation_m must be > 0";
  if (!(keyframe_rotation_deg > 0)) return "keyframe_rotation_deg must be > 0";
  if (!(keyframe_tracked_share > 0 && keyframe_tracked_share <= 1)) {
    return "keyframe_tracked_share must be in (0, 1]";
  }
  if (!(fix_keyframe_interval_s >= 0)) return "fix_keyframe_interval_s must be >= 0";
  if (local_keyframes < 2) return "local_keyframes must be >= 2";
  if (ba_iterations < 1) return "ba_iterations must be >= 1";
  if (!(ba_huber_px > 0)) return "ba_huber_px must be > 0";
  if (!(min_fix_sigma_m > 0)) return "min_fix_sigma_m must be > 0";
  if (!(prior_rotation_deg > 0)) return "prior_rotation_deg must be > 0";
  if (!(drift_per_m >= 0)) return "drift_per_m must be >= 0";
  if (auto e = fix_bias.Check()) return "fix_bias: " + *e;
  if (!(max_fix_disagreement_m > 0)) return "max_fix_disagreement_m must be > 0";
  if (max_fixes_off_map < 0) return "max_fixes_off_map must be >= 0";
  if (!(max_prediction_error_m > 0)) return "max_prediction_error_m must be > 0";
  if (!(max_speed_mps > 0)) return "max_speed_mps must be > 0";
  if (!(speed_time_constant_s > 0)) return "speed_time_constant_s must be > 0";
  if (!(max_velocity_error_mps >= 0)) return "max_velocity_error_mps must be >= 0";
  if (!(bridge_min_parallax_deg > 0)) return "bridge_min_parallax_deg must be > 0";
  if (!(bridge_ransac_px > 0)) return "bridge_ransac_px must be > 0";
  if (!(max_bridge_turn_deg > 0 && max_bridge_turn_deg <= 180)) {
    return "max_bridge_turn_deg must be in (0, 180]";
  }
  if (!(max_bridge_s >= 0)) return "max_bridge_s must be >= 0";
  if (!(max_standing_turn_s >= 0)) return "max_standing_turn_s must be >= 0";
  if (!(turn_inlier_deg > 0)) return "turn_inlier_deg must be > 0";
  if (!(max_turn_s >= 0)) return "max_turn_s must be >= 0";
  if (!(max_blind_s >= 0)) return "max_blind_s must be >= 0";
  if (!(attitude_sigma_deg >= 0 && attitude_sigma_deg <= 45)) {
    return "attitude_sigma_deg must be in [0, 45]";
  }
  if (!(attitude_drift_deg_per_s >= 0 && std::isfinite(attitude_drift_deg_per_s))) {
    return "attitude_drift_deg_per_s must be >= 0";
  }
  if (!(camera_height_sigma_m >= 0 && std::isfinite(camera_height_sigma_m))) {
    return "camera_height_sigma_m must be >= 0";
  }
  if (!(init_attitude_agreement_deg >= 0 && init_attitude_agreement_deg <= 45)) {
    return "init_attitude_agreement_deg must be in [0, 45]";
  }
  if (!(bridge_attitude_agreement_deg >= 0 && bridge_attitude_agreement_deg <= 45)) {
    return "bridge_attitude_agreement_deg must be in [0, 45]";
  }
  if (!(blind_turn_agreement_deg >= 0 && blind_turn_agreement_deg <= 45)) {
    return "blind_turn_agreement_deg must be in [0, 45]";
  }
  if (!(bridge_position_sigma_m > 0)) return "bridge_position_sigma_m must be > 0";
  if (!(max_resume_s >= 0 && std::isfinite(max_resume_s))) return "max_resume_s must be >= 0";
  if (!(max_resume_attitude_age_s >= 0 && std::isfinite(max_resume_attitude_age_s))) {
    return "max_resume_attitude_age_s must be >= 0";
  }
  if (bridge_attitude_min_inliers < 2) return "bridge_attitude_min_inliers must be >= 2";
  if (!(stand_window_s > 0 && std::isfinite(stand_window_s))) return "stand_window_s must be > 0";
  if (!(stand_speed_mps >= 0)) return "stand_speed_mps must be >= 0";
  if (auto e = floor_step.Check()) return "floor_step: " + *e;
  if (!(floor_sigma_m >= 0 && std::isfinite(floor_sigma_m))) return "floor_sigma_m must be >= 0";
  if (floor_min_points < 3) return "floor_min_points must be >= 3";
  if (!(floor_band > 1 && std::isfinite(floor_band))) return "floor_band must be > 1";
  if (floor_height_fixes < 1) return "floor_height_fixes must be >= 1";
  if (!(floor_fix_max_tilt_deg > 0)) return "floor_fix_max_tilt_deg must be > 0";
  if (reloc_keyframes < 0) return "reloc_keyframes must be >= 0";
  if (reloc_min_inliers < 6) return "reloc_min_inliers must be >= 6";
  if (max_keyframes < local_keyframes) return "max_keyframes must be >= local_keyframes";
  if (auto e = refine.Check()) return "refine: " + *e;
  if (auto e = heading_reference.Check()) return "heading_reference: " + *e;
  if (!(heading_max_sigma_deg >= 0 && std::isfinite(heading_max_sigma_deg))) {
    return "heading_max_sigma_deg must be >= 0";
  }
  if (!(heading_reading_sigma_deg > 0 && std::isfinite(heading_reading_sigma_deg))) {
    return "heading_reading_sigma_deg must be > 0";
  }
  if (!(heading_min_correction_deg >= 0 && std::isfinite(heading_min_correction_deg))) {
    return "heading_min_correction_deg must be >= 0";
  }
  if (!(heading_max_rate_deg_s > 0)) return "heading_max_rate_deg_s must be > 0";
  if (!(heading_drift_deg_per_sqrt_m >= 0 && std::isfinite(heading_drift_deg_per_sqrt_m))) {
    return "heading_drift_deg_per_sqrt_m must be >= 0";
  }
  if (!(heading_turn_share >= 0 && heading_turn_share <= 1)) {
    return "heading_turn_share must be in [0, 1]";
  }
  return std::nullopt;
}

struct Tracker::State {
  Intrinsics k;
  TrackerOptions o;
  double scale = 1.0;  // image width / 640: pixel radii scale with it

  std::unordered_map<int64_t, MapPoint> points;
  std::deque<Keyframe> keyframes;
  int64_t next_point = 0;
  size_t floor = 0;
  std::optional<Keyframe> pending;  // the first fixed frame, waiting for a second to start the map
  std::optional<Keyframe> latest_fixed;  // the last fixed frame while there is no map

  // The previous frame's features and rays when it had a pose, for bridging; since when frames
  // have been bridged (both clocks stop on blind frames, which count in blind_s instead).
  Features prev_features;
  std::vector<Eigen::Vector3d> prev_rays;
  std::optional<double> bridging_since, travelling_since;
  double blind_s = 0.0;
  bool bridge_began_standing = false;
  // Since a resumed map's start, until a fix: every bridged step is measured on the floor where
  // it can be (one of no known length loses the map again), and the first measured step sets
  // the walking speed (none was known).
  bool speed_from_floor = false;
  bool speed_measured = false;
  // Frames in a row the map could not place that a fix did (max_fixes_off_map).
  int fixes_off_map = 0;
  // The centres of the last placed frames (about stand_window_s of them), to tell whether the
  // user stands: fixes jitter by centimetres from frame to frame, a walking speed from them
  // would not be zero.
  std::deque<std::pair<double, Eigen::Vector3d>> recent;
  // Motion model: the last two tracked poses (and `pace`, below: the walking speed of the frames
  // placed by the map or a fix).
  std::optional<Rigid3d> last_pose, prev_pose;
  std::optional<Eigen::Quaterniond> last_attitude;  // the phone's attitude with last_pose
  // A map a fix restarted (TrackerOptions::walking_restart_from_one_fix): set by the restart and
  // cleared with the map. `provisional_first` is the fixed frame such a map, started from one
  // fixed frame for a walking user, waited with for a second.
  bool restarted_by_fix = false;
  std::optional<Keyframe> provisional_first;
  double last_t = 0.0, prev_t = 0.0;
  // The user's walking speed: the plain mean of the steps measured until it spans
  // speed_time_constant_s of them, smoothed over that time after. A smoothing started from 0
  // takes a user walking off from their first fixes for a slower one (door to reception, walks
  // suite, seed 1: 1.07 m/s after 2.5 s at 1.2 m/s, 1.16 m/s so), and the bridge that followed
  // shortened each of its 30 steps by as much. A map a fix restarts keeps it.
  struct Pace {
    double mps = 0.0;
    double span_s = 0.0;  // the time `mps` averages, at most speed_time_constant_s
  };
  Pace pace;
  // One more step measured: `step_m` walked in `dt` > 0 s (`restart`: the first to count).
  void MeasureSpeed(double step_m, double dt, bool restart) {
    if (restart) pace.span_s = 0.0;
    pace.span_s = std::min(o.speed_time_constant_s, pace.span_s + dt);
    const double w = std::min(1.0, dt / pace.span_s);
    pace.mps += w * (std::min(step_m / dt, o.max_speed_mps) - pace.mps);
  }
  // The heights of the last fixes' cameras above the floor (at most floor_height_fixes; only
  // fixes the gravity reading confirms): their median is the height the user holds the phone at
  // (PhoneHeight). They outlive the map.
  std::deque<double> fix_heights;
  // The motion model's velocity was measured (a frame placed by the map, a fix or a step seen
  // in the images) since the last frame that was not placed: a turn's guessed centre after
  // that frame carries no velocity.
  bool velocity_known = false;
  // Fixes.
  double last_fix_keyframe_t = -std::numeric_limits<double>::infinity();
  double distance_since_fix = 0.0;
  double fix_variance = 0.01;  // per axis, m^2: the last fix's, after fusing it with the track
  FixBias fix_bias;            // the recent agreeing fixes' innovations (TrackerOptions)
  // The last fix that disagreed with the track, and when.
  std::optional<Eigen::Vector3d> disagreeing_in_floor;
  double disagreeing_t = 0.0;
  // Resuming a lost map (TrackerOptions::max_resume_s); all of it outlives the map. Where the
  // user was last placed when the map was lost with no points (kept while only a resumed frame
  // was placed since); the attitude's reference turned into the floor frame at the last frame a
  // fix or the map placed, and when.
  struct LostAt {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double t_s = 0.0;
    double walking_speed = 0.0;
  };
  std::optional<LostAt> lost_at;
  std::optional<Eigen::Matrix3d> ref_from_floor;
  double ref_from_floor_t = 0.0;
  // The attitude's heading tied to the floor by the fixes (TrackerOptions::heading_reference),
  // and the variances (rad^2) of the track's heading: the map's since the last fix, and the
  // bridge's, which starts from the map's. All outlive the map.
  HeadingReference heading_ref;
  double map_heading_variance = 0.0;
  double bridge_heading_variance = 0.0;

  // A fix: the track's heading is the fix's; with the attitude, the fix's heading against the
  // attitude's, for the reference.
  void AddHeadingFix(const Fix& fix, double t,
                     const std::optional<Eigen::Quaterniond>& ref_from_cam,
                     const std::optional<Eigen::Matrix3d>& cam_now_from_last) {
    if (!(o.heading_max_sigma_deg > 0)) return;
    const double sigma = o.heading_reference.fix_sigma_deg * kDeg;
    map_heading_variance = bridge_heading_variance = sigma * sigma;
    if (!ref_from_cam || !SlowAttitude(t, cam_now_from_last)) return;
    heading_ref.Add(t, FloorFromRef(fix.cam_from_floor.rotation, *ref_from_cam));
  }
  // A frame the map or a bridge placed `step_m` from the last.
  void GrowHeadingVariance(double step_m, bool bridged) {
    const double drift = o.heading_drift_deg_per_sqrt_m * kDeg;
    map_heading_variance += drift * drift * step_m;
    if (!bridged) bridge_heading_variance = map_heading_variance;
  }
  // Holds a bridged pose's heading to the attitude's (TrackerOptions::heading_max_sigma_deg),
  // turning it about its centre. The map is left as it is: its heading is not the bridge's.
  void HoldBridgedHeading(Rigid3d& cam_from_floor, double t, const Eigen::Quaterniond& ref_from_cam,
                          const std::optional<Eigen::Matrix3d>& cam_now_from_last) {
    if (!(o.heading_max_sigma_deg > 0) || !last_pose) return;
    if (o.heading_standing_bridges_only && !bridge_began_standing) return;
    const double turn =
        o.heading_turn_share * AngleDeg(cam_from_floor.rotation, last_pose->rotation) * kDeg;
    bridge_heading_variance += turn * turn;
    if (!SlowAttitude(t, cam_now_from_last)) return;
    const std::optional<HeadingPrediction> p = heading_ref.Predict(t);
    if (!p || p->sigma_rad > o.heading_max_sigma_deg * kDeg) return;
    const Eigen::Matrix3d floor_from_cam = p->FloorFromCam(ref_from_cam);
    const double reading = o.heading_reading_sigma_deg * kDeg;
    const double measured = p->sigma_rad * p->sigma_rad + reading * reading;
    const double off = YawRad(floor_from_cam * cam_from_floor.rotation);
    if (std::abs(off) < o.heading_min_correction_deg * kDeg) return;
    const double gain = bridge_heading_variance / (bridge_heading_variance + measured);
    bridge_heading_variance *= 1.0 - gain;
    const double yaw = gain * off;
    cam_from_floor =
        CamFromFloor(cam_from_floor.rotation *
                         Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                     CentreInFloor(cam_from_floor));
  }
  // The attitude turned slowly enough since the last placed frame for its reading's lag not to
  // matter.
  bool SlowAttitude(double t, const std::optional<Eigen::Matrix3d>& cam_now_from_last) const {
    if (!cam_now_from_last || !(t > last_t)) return false;
    const double rate = AngleDeg(*cam_now_from_last, Eigen::Matrix3d::Identity()) / (t - last_t);
    return rate <= o.heading_max_rate_deg_s;
  }

  bool CanResume(double t, bool with_attitude) const {
    return with_attitude && o.max_resume_s > 0 && keyframes.empty() && lost_at &&
           t - lost_at->t_s <= o.max_resume_s && ref_from_floor &&
           t - ref_from_floor_t <= o.max_resume_attitude_age_s;
  }

  // Applies a correction of the floor frame (new_from_old, acting on points) to the map and the
  // motion model.
  void MoveMap(const Rigid3d& new_from_old) {
    const Rigid3d old_from_new = new_from_old.Inverse();
    for (auto& [id, p] : points) {
      p.position = new_from_old * p.position;
      p.seen_from = new_from_old * p.seen_from;
    }
    for (Keyframe& kf : keyframes) kf.cam_from_floor = kf.cam_from_floor * old_from_new;
    MoveMotion(new_from_old);
  }
  // The motion model's poses and recent centres, moved with the map around them.
  void MoveMotion(const Rigid3d& new_from_old) {
    const Rigid3d old_from_new = new_from_old.Inverse();
    if (last_pose) last_pose = *last_pose * old_from_new;
    if (prev_pose) prev_pose = *prev_pose * old_from_new;
    for (auto& [t, c] : recent) c = new_from_old * c;
  }

  // Where the user went over the last stand_window_s (net), per second; nothing before there
  // are frames over half of it.
  std::optional<Eigen::Vector3d> NetVelocity() const {
    if (recent.size() < 2) return std::nullopt;
    const double span = recent.back().first - recent.front().first;
    if (span < 0.5 * o.stand_window_s) return std::nullopt;
    return (recent.back().second - recent.front().second) / span;
  }
  void AddFixHeight(double z) {
    fix_heights.push_back(z);
    while (static_cast<int>(fix_heights.size()) > o.floor_height_fixes) fix_heights.pop_front();
  }
  // Off the per-frame path: only the map upkeep asks.
  std::optional<double> PhoneHeight() const {
    if (fix_heights.empty()) return std::nullopt;
    return Median({fix_heights.begin(), fix_heights.end()});
  }
  bool Standing() const {
    const auto v = NetVelocity();
    return v && v->norm() < o.stand_speed_mps;
  }

  void ClearMap() {
    points.clear();
    keyframes.clear();
    pending.reset();
    latest_fixed.reset();
    recent.clear();
    last_pose.reset();
    prev_pose.reset();
    velocity_known = false;
    last_attitude.reset();
    restarted_by_fix = false;
    provisional_first.reset();
    pace = Pace();
    disagreeing_in_floor.reset();
    distance_since_fix = 0.0;
    bridging_since.reset();
    travelling_since.reset();
    blind_s = 0.0;
    speed_from_floor = speed_measured = false;
    fixes_off_map = 0;
    fix_bias.Clear();
    prev_features = Features();
    prev_rays.clear();
    last_fix_keyframe_t = -std::numeric_limits<double>::infinity();
  }

  // A keyframe at `pose`, placed to within `position_covariance` (the frame's TrackResult's).
  Keyframe MakeKeyframe(const Features& f, const std::vector<Eigen::Vector3d>& rays, double t,
                        const Rigid3d& pose, const Eigen::Matrix3d& position_covariance,
                        const std::optional<Eigen::Vector3d>& gravity,
                        const std::optional<Eigen::Quaterniond>& ref_from_cam) const {
    Keyframe kf;
    kf.t_s = t;
    kf.position_sigma_m =
        std::sqrt(std::max(0.0, position_covariance(0, 0) + position_covariance(1, 1)));
    kf.ref_from_cam = ref_from_cam;
    kf.PlaceAt(pose);
    kf.features = f;
    kf.rays = rays;
    kf.point_of.assign(f.size(), -1);
    if (gravity && gravity->norm() > 0) kf.down_in_cam = gravity->normalized();
    return kf;
  }

  BundlePrior PriorOf(const Fix& fix) const {
    BundlePrior p;
    p.position_in_floor = fix.position_in_floor;
    p.position_covariance = fix.position_covariance;
    const double min_var = o.min_fix_sigma_m * o.min_fix_sigma_m;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(p.position_covariance);
    const Eigen::Vector3d ev = eig.eigenvalues().cwiseMax(min_var);
    p.position_covariance = eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
    p.cam_from_floor_rotation = fix.cam_from_floor.rotation;
    p.rotation_sigma_deg = o.prior_rotation_deg;
    return p;
  }

  // The track's uncertainty beyond its pose's own: that of the fixes the map was built from, and
  // the drift since the last fix.
  Eigen::Matrix3d TrackCovariance() const {
    const double drift = o.drift_per_m * distance_since_fix;
    return Eigen::Matrix3d::Identity() * (fix_variance + drift * drift);
  }
  // A fix farther from the motion model's guess than the user can have gone since the last
  // pose (max_speed_mps), beyond max_fix_disagreement_m and 3 sigma of the track's and the
  // fix's uncertainty.
  bool Unreachable(const Fix& fix, const Rigid3d& predicted, double t) const {
    const Eigen::Matrix3d sum = TrackCovariance() + PriorOf(fix).position_covariance;
    return (fix.position_in_floor - CentreInFloor(predicted)).norm() >
           o.max_fix_disagreement_m + o.max_speed_mps * std::max(0.0, t - last_t) +
               3.0 * std::sqrt(sum.trace());
  }
  // A fix that agrees with the last one that disagreed with the track, 2 s ago at most: two
  // such in a row say the track is wrong.
  bool SecondDisagreeing(const Fix& fix, double t) const {
    return disagreeing_in_floor && t - disagreeing_t <= 2.0 &&
           (*disagreeing_in_floor - fix.position_in_floor).norm() <= o.max_fix_disagreement_m;
  }

  // A point seen at normalised rays a and b from two poses (linear triangulation), checked.
  std::optional<Eigen::Vector3d> Triangulate(const Rigid3d& pa, const Eigen::Vector2d& a,
                                             const Rigid3d& pb, const Eigen::Vector2d& b) const {
    Eigen::Matrix4d m;
    const auto rows = [&](const Rigid3d& p, const Eigen::Vector2d& x, int r) {
      Eigen::Matrix<double, 3, 4> proj;
      proj << p.rotation, p.translation;
      m.row(r) = x.x() * proj.row(2) - proj.row(0);
      m.row(r + 1) = x.y() * proj.row(2) - proj.row(1);
    };
    rows(pa, a, 0);
    rows(pb, b, 2);
    const Eigen::JacobiSVD<Eigen::Matrix4d> svd(m, Eigen::ComputeFullV);
    const Eigen::Vector4d h = svd.matrixV().col(3);
    if (std::abs(h[3]) < 1e-12) return std::nullopt;
    const Eigen::Vector3d x = h.head<3>() / h[3];
    const Eigen::Vector3d qa = pa * x, qb = pb * x;
    if (qa.z() < 0.2 || qb.z() < 0.2) return std::nullopt;
    if (qa.z() > o.max_point_depth_m || qb.z() > o.max_point_depth_m) return std::nullopt;
    const Eigen::Vector3d ra = x - CentreInFloor(pa), rb = x - CentreInFloor(pb);
    const double parallax = std::acos(std::clamp(ra.normalized().dot(rb.normalized()), -1.0, 1.0));
    if (parallax < o.min_parallax_deg * kDeg) return std::nullopt;
    const double ea = ((qa.head<2>() / qa.z()) - a).norm() * k.fx;
    const double eb = ((qb.head<2>() / qb.z()) - b).norm() * k.fx;
    if (ea > o.max_point_error_px || eb > o.max_point_error_px) return std::nullopt;
    return x;
  }

  // The map's start from two fixed keyframes: the second's pose relative to the first from the
  // images (the essential matrix: its rotation and direction of travel), the step's length the
  // fixes' baseline along that direction. Fixes a few tenths of a metre apart jitter by as much
  // as the step: triangulating between the fixes' own poses bends the whole map. No pose when
  // the images do not show the motion (the fixes' poses are used as they are), and `wait` when
  // they show a step more than 60 degrees off the fixes' baseline (its length is not known yet:
  // a later fix farther away tells it).
  struct Start {
    std::optional<Rigid3d> cam_from_floor;
    bool wait = false;
  };
  Start StartPose(const Keyframe& a, const Keyframe& b,
                  const Eigen::Vector3d& baseline_in_floor) const {
    MatchOptions mo;
    mo.max_hamming = o.max_hamming;
    const std::vector<Match> ms = MatchFeatures(a.features, b.features, mo);
    if (static_cast<int>(ms.size()) < o.min_init_points) return {};
    std::vector<Eigen::Vector2d> pa, pb;
    for (const Match& m : ms) {
      pa.push_back(PinholePixel(k, a.rays[static_cast<size_t>(m.query)]));
      pb.push_back(PinholePixel(k, b.rays[static_cast<size_t>(m.train)]));
    }
    const Intrinsics pinhole = Pinhole(k);
    RelativePoseOptions ro;
    ro.ransac_threshold_px = o.bridge_ransac_px * scale;
    ro.max_iterations = 1000;
    ro.min_inliers = o.min_init_points;
    RelativePose rp = EstimateRelativePose(pa, pinhole, pb, pinhole, ro);
    // Walking forward, the essential matrix can trade rotation for translation: 6 of the 25 maps
    // started on the mall's walks (walks suite, seed 3) were turned 1.1-3.3 degrees by it, and
    // tracked so. One that disagrees with the attitude's turn between the two frames takes that
    // turn, and the direction of the step given it; unless no direction given that turn explains
    // min_init_points matches, when the images' own motion stays.
    if (o.init_attitude_agreement_deg > 0 && rp.ok && a.ref_from_cam && b.ref_from_cam) {
      const Eigen::Matrix3d b_from_a =
          AttitudeTurn(*a.ref_from_cam, *b.ref_from_cam).toRotationMatrix();
      if (RotationAngleDeg(rp.rotation, b_from_a) > o.init_attitude_agreement_deg) {
        RelativePose given =
            EstimateTranslationGivenRotation(pa, pinhole, pb, pinhole, b_from_a, ro);
        if (given.ok) rp = std::move(given);
      }
    }
    if (!rp.ok) return {};
    const Eigen::Matrix3d rotation = rp.rotation * a.cam_from_floor.rotation;
    const Eigen::Vector3d direction_in_floor = -(rotation.transpose() * rp.translation);
    const double step_m = baseline_in_floor.dot(direction_in_floor);
    if (step_m < 0.5 * baseline_in_floor.norm()) return {std::nullopt, true};
    return {
        Rigid3d{rotation, rp.rotation * a.cam_from_floor.translation + step_m * rp.translation}};
  }

  // New points from the unmatched keypoints of two keyframes. Returns how many.
  int Grow(Keyframe& a, Keyframe& b) {
    std::vector<size_t> ra, rb;
    for (size_t i = 0; i < a.point_of.size(); ++i) {
      if (!Has(a.point_of[i])) ra.push_back(i);
    }
    for (size_t i = 0; i < b.point_of.size(); ++i) {
      if (!Has(b.point_of[i])) rb.push_back(i);
    }
    if (ra.empty() || rb.empty()) return 0;
    MatchOptions mo;
    mo.max_hamming = o.max_hamming;
    const std::vector<Match> matches =
        MatchFeatures(SelectRows(a.features, ra), SelectRows(b.features, rb), mo);
    int made = 0;
    for (const Match& m : matches) {
      const size_t ia = ra[static_cast<size_t>(m.query)];
      const size_t ib = rb[static_cast<size_t>(m.train)];
      const auto x = Triangulate(a.cam_from_floor, a.rays[ia].head<2>(), b.cam_from_floor,
                                 b.rays[ib].head<2>());
      if (!x) continue;
      MapPoint p;
      p.position = *x;
      p.seen_from = CentreInFloor(b.cam_from_floor);
      p.tracked_from = b.tracked_centre;
      p.seen_t_s = b.t_s;
      p.seen_from_sigma_m = b.position_sigma_m;
      const cv::Point2f& pixel = b.features.keypoints[ib].pt;
      p.seen_pixel = {pixel.x, pixel.y};
      p.descriptor = b.features.descriptors.row(static_cast<int>(ib)).clone();
      p.observations = 2;
      const int64_t id = next_point++;
      points.emplace(id, std::move(p));
      a.point_of[ia] = id;
      b.point_of[ib] = id;
      ++made;
    }
    return made;
  }

  Rigid3d Predict(double t) const {
    if (!prev_pose || !(last_t > prev_t)) return *last_pose;
    const double s = std::clamp((t - last_t) / (last_t - prev_t), 0.0, 3.0);
    // No faster than a person walks: a wrong last pose must not send the guess away.
    const Eigen::Vector3d step = CentreInFloor(*last_pose) - CentreInFloor(*prev_pose);
    const double speed = step.norm() / (last_t - prev_t);
    const Eigen::Vector3d velocity_step =
        speed > o.max_speed_mps ? Eigen::Vector3d(step * (o.max_speed_mps / speed)) : step;
    const Eigen::AngleAxisd d(last_pose->rotation * prev_pose->rotation.transpose());
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(d.angle() * s, d.axis()).toRotationMatrix() * last_pose->rotation;
    const Eigen::Vector3d c = CentreInFloor(*last_pose) + velocity_step * s;
    return CamFromFloor(r, c);
  }

  // Map points projected through `pose`, each matched to the best keypoint near its projection.
  std::vector<PointMatch> GuidedMatch(const Features& f, const KeypointGrid& grid,
                                      const Rigid3d& pose, double radius, bool count) {
    std::vector<std::pair<int, int64_t>> best_of_keypoint(f.size(), {INT32_MAX, -1});
    const int bytes = f.descriptors.cols;
    for (auto& [id, p] : points) {
      const Eigen::Vector3d q = pose * p.position;
      if (q.z() < 0.2) continue;
      const auto px = ProjectToPixel(k, q);
      if (!px || !k.Contains(*px)) continue;
      if (count) ++p.projected;
      int best = INT32_MAX, second = INT32_MAX, best_i = -1;
      const uchar* d = p.descriptor.ptr<uchar>(0);
      grid.ForEachNear(*px, radius, [&](int i) {
        const cv::Point2f& kp = f.keypoints[static_cast<size_t>(i)].pt;
        if (std::hypot(static_cast<double>(kp.x) - px->x(), static_cast<double>(kp.y) - px->y()) >
            radius)
          return;
        const int h = HammingDistance(d, f.descriptors.ptr<uchar>(i), bytes);
        if (h < best) {
          second = best;
          best = h;
          best_i = i;
        } else if (h < second) {
          second = h;
        }
      });
      if (best_i < 0 || best > o.max_hamming) continue;
      if (second != INT32_MAX && best > o.ratio * second) continue;
      auto& slot = best_of_keypoint[static_cast<size_t>(best_i)];
      if (best < slot.first) slot = {best, id};
    }
    std::vector<PointMatch> out;
    for (size_t i = 0; i < best_of_keypoint.size(); ++i) {
      if (best_of_keypoint[i].second >= 0) {
        out.push_back({static_cast<int>(i), best_of_keypoint[i].second});
      }
    }
    return out;
  }

  // The pose from matched map points: PnP RANSAC first when the initial pose may be far off,
  // then the Ceres refinement (with the gravity prior) and its inliers.
  PoseEstimate SolvePose(const Features& f, const std::vector<PointMatch>& matches,
                         const Rigid3d& initial, const std::optional<Eigen::Vector3d>& gravity,
                         bool ransac, int min_inliers) const {
    PoseEstimate out;
    if (static_cast<int>(matches.size()) < min_inliers) return out;
    std::vector<Eigen::Vector3d> xs;
    std::vector<Eigen::Vector2d> px;
    // At most max_pose_points, spread over the matches: more add time, not precision.
    const size_t stride =
        std::max<size_t>(1, matches.size() / static_cast<size_t>(o.max_pose_points) +
                                (matches.size() % static_cast<size_t>(o.max_pose_points) ? 1 : 0));
    std::vector<PointMatch> used;
    for (size_t i = 0; i < matches.size(); i += stride) used.push_back(matches[i]);
    for (const PointMatch& m : used) {
      xs.push_back(points.at(m.point).position);
      const cv::Point2f& p = f.keypoints[static_cast<size_t>(m.keypoint)].pt;
      px.emplace_back(p.x, p.y);
    }
    Rigid3d start = initial;
    std::vector<size_t> use(used.size());
    for (size_t i = 0; i < use.size(); ++i) use[i] = i;
    if (ransac) {
      std::vector<cv::Point3d> obj;
      std::vector<cv::Point2d> img;
      for (size_t i = 0; i < xs.size(); ++i) {
        obj.emplace_back(xs[i].x(), xs[i].y(), xs[i].z());
        const Eigen::Vector3d r = RayThroughPixel(k, px[i]);
        img.emplace_back(r.x(), r.y());
      }
      cv::Mat rvec, tvec;
      std::vector<int> inl;
      const float thr = static_cast<float>(o.inlier_px * scale / k.fx);
      bool solved = false;
      try {  // degenerate samples (nearly coincident points) make OpenCV assert: no pose
        solved = cv::solvePnPRansac(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec,
                                    false, 200, thr, 0.999, inl, cv::SOLVEPNP_EPNP);
      } catch (const cv::Exception&) {
        solved = false;
      }
      if (!solved || static_cast<int>(inl.size()) < min_inliers) return out;
      cv::Mat r;
      cv::Rodrigues(rvec, r);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) start.rotation(i, j) = r.at<double>(i, j);
        start.translation[i] = tvec.at<double>(i);
      }
      use.clear();
      for (int i : inl) use.push_back(static_cast<size_t>(i));
    }
    for (int round = 0; round < 2; ++round) {
      std::vector<Eigen::Vector3d> sx;
      std::vector<Eigen::Vector2d> sp;
      for (size_t i : use) {
        sx.push_back(xs[i]);
        sp.push_back(px[i]);
      }
      if (static_cast<int>(sx.size()) < min_inliers) return out;
      const RefinedPose r = RefinePose(sx, sp, k, start, gravity, o.refine);
      start = r.cam_from_floor;
      out.position_covariance = r.position_covariance;
      const double thr = std::max(o.inlier_px * scale, 3.0 * r.sigma_px);
      // Inliers among all matches under the refined pose.
      use.clear();
      for (size_t i = 0; i < xs.size(); ++i) {
        const auto p = ProjectToPixel(k, start * xs[i]);
        if (p && (*p - px[i]).norm() < thr) use.push_back(i);
      }
    }
    if (static_cast<int>(use.size()) < min_inliers) return out;
    out.ok = true;
    out.cam_from_floor = start;
    for (size_t i : use) out.inliers.push_back(used[i]);
    return out;
  }

  std::vector<Eigen::Vector3d> Rays(const Features& f) const {
    std::vector<Eigen::Vector3d> rays;
    rays.reserve(f.size());
    for (const cv::KeyPoint& p : f.keypoints) {
      rays.push_back(RayThroughPixel(k, Eigen::Vector2d(p.pt.x, p.pt.y)));
    }
    return rays;
  }

  // The motion from the previous frame when the map cannot place this one (TrackerOptions,
  // bridging).
  struct Bridged {
    Rigid3d cam_from_floor;
    bool travelled = false;  // the direction of travel was seen (else: rotation only)
    bool blind = false;      // nothing matched: the attitude's rotation on the motion model
    bool measured = false;   // the step's length measured (the floor under the phone)
  };
  // `cam_now_from_last` is the attitude's change since the last pose, when the
  // phone sends its attitude: the rotation is then known and a turn needs no matches.
  std::optional<Bridged> Bridge(const Features& f, const std::vector<Eigen::Vector3d>& rays,
                                const Rigid3d& predicted, double t,
                                const std::optional<Eigen::Matrix3d>& cam_now_from_last) const {
    if (!last_pose) return std::nullopt;
    // A turn about the motion model's centre, or where the user stands; a blind one steps at the
    // walking speed (Carried).
    const auto turn = [&](const Eigen::Matrix3d& now_from_before, bool blind) {
      return Bridged{CamFromFloor(now_from_before * last_pose->rotation,
                                  blind ? Carried(predicted, t) : Stood(predicted)),
                     false, blind};
    };
    std::vector<Match> ms;
    if (prev_features.size() > 0 && f.size() > 0) {
      MatchOptions mo;
      mo.max_hamming = o.max_hamming;
      ms = MatchFeatures(prev_features, f, mo);
    }
    // Unit directions of each match in the previous and in this frame.
    std::vector<Eigen::Vector3d> before, now;
    std::vector<Eigen::Vector2d> px_before, px_now;  // undistorted pixels
    for (const Match& m : ms) {
      const Eigen::Vector3d& a = prev_rays[static_cast<size_t>(m.query)];
      const Eigen::Vector3d& b = rays[static_cast<size_t>(m.train)];
      before.push_back(a.normalized());
      now.push_back(b.normalized());
      px_before.push_back(PinholePixel(k, a));
      px_now.push_back(PinholePixel(k, b));
    }
    const Intrinsics pinhole = Pinhole(k);
    RelativePoseOptions ro;
    ro.ransac_threshold_px = o.bridge_ransac_px * scale;
    ro.max_iterations = 500;
    // The images' own motion first: the attitude's rotation is noisier than theirs over a
    // frame, and a step's direction takes its error for sideways motion.
    if (static_cast<int>(ms.size()) >= o.min_tracked) {
      ro.min_inliers = o.min_tracked;
      // `rotation`: the turn the parallax is measured beyond, and a standing user's turn below.
      std::optional<Eigen::Matrix3d> rotation = Rotated(before, now);
      RelativePose rp = EstimateRelativePose(px_before, pinhole, px_now, pinhole, ro);
      // Walking forward, the essential matrix can trade rotation for translation (5.6 degrees on
      // one frame of a walk, kept by every bridged frame after it): one that disagrees with the
      // attitude is not believed. The attitude's turn is then the step's, its direction found
      // given it, and the turn of every check below.
      if (o.bridge_attitude_agreement_deg > 0 && rp.ok && cam_now_from_last &&
          RotationAngleDeg(rp.rotation, *cam_now_from_last) > o.bridge_attitude_agreement_deg) {
        rp = EstimateTranslationGivenRotation(px_before, pinhole, px_now, pinhole,
                                              *cam_now_from_last, ro);
        rotation = cam_now_from_last;
      }
      const Travel travel = Travelled(before, now, rp, rotation, t);
      if (travel.pose) return Bridged{*travel.pose, true, false, travel.measured};
      if (travel.unknown_length) {
        // Seen to move, with no length for the step: not a turn in place either. Unless the
        // user stood and the attitude turned as the images did: a fast turn where they stand
        // (its blur shows a step that is not there), carried as a blind frame.
        const bool standing_turn =
            bridge_began_standing && rotation && cam_now_from_last &&
            RotationAngleDeg(*rotation, *cam_now_from_last) <= o.blind_turn_agreement_deg;
        if (!standing_turn) return std::nullopt;
        return turn(*rotation, true);
      }
      if (rotation) {
        // A walking user's frame that shows no step, turned as the attitude says: carried along
        // the motion model as a blind frame is (a passer-by filling the view moves with them).
        return turn(*rotation, cam_now_from_last && velocity_known &&
                                   RotationAngleDeg(*rotation, *cam_now_from_last) <=
                                       o.blind_turn_agreement_deg);
      }
    }
    if (!cam_now_from_last) return std::nullopt;
    // Too few matches for the images' motion (a blurred frame): the attitude's rotation, and
    // the step's direction given it.
    if (static_cast<int>(ms.size()) >= o.bridge_attitude_min_inliers) {
      ro.min_inliers = o.bridge_attitude_min_inliers;
      const Travel travel =
          Travelled(before, now,
                    EstimateTranslationGivenRotation(px_before, pinhole, px_now, pinhole,
                                                     *cam_now_from_last, ro),
                    cam_now_from_last, t);
      if (travel.pose) return Bridged{*travel.pose, true, false, travel.measured};
      // A step of no known length: lost, unless the user stood. Then it is their fast turn
      // (the attitude lags the images by up to tens of milliseconds, so the few matches of a
      // blurred frame show a step where there is none), carried as a blind frame.
      if (travel.unknown_length) {
        if (!bridge_began_standing) return std::nullopt;
        return turn(*cam_now_from_last, true);
      }
    }
    // Nothing to see: carried along the motion model only while it has the user's velocity
    // or the user stands.
    return turn(*cam_now_from_last, static_cast<int>(ms.size()) < o.bridge_attitude_min_inliers &&
                                        (velocity_known || Standing()));
  }

  // The centre of a frame that shows no step: where the user stands, else the motion model's.
  // (A standing user's motion model has the velocity of two fixes a frame apart, their noise:
  // held for a turn of a few seconds, it walked a standing user off by up to 0.5 m.)
  Eigen::Vector3d Stood(const Rigid3d& predicted) const {
    return Standing() ? CentreInFloor(*last_pose) : CentreInFloor(predicted);
  }
  // A blind frame's centre: the motion model's step taken at the smoothed walking speed (the
  // last step alone is noisy: two fixes a frame apart), unless the user stands.
  Eigen::Vector3d Carried(const Rigid3d& predicted, double t) const {
    const Eigen::Vector3d from = CentreInFloor(*last_pose);
    const Eigen::Vector3d step = CentreInFloor(predicted) - from;
    if (Standing() || pace.mps < o.stand_speed_mps || step.norm() < 1e-6) {
      return Stood(predicted);
    }
    const double dt = std::max(0.0, t - last_t);
    return from + step * (std::min(pace.mps, o.max_speed_mps) * dt / step.norm());
  }

  // The motion `rp` between the previous frame and this one (its rotation the attitude's or
  // the essential matrix's), when the matches show enough parallax beyond `rotation` (the
  // known or the best pure one): this frame's pose, when the step's length is known and it
  // goes the way the user was going.
  struct Travel {
    std::optional<Rigid3d> pose;
    bool unknown_length = false;  // a step seen (parallax), of no known length
    bool measured = false;        // its length from the floor
  };
  Travel Travelled(const std::vector<Eigen::Vector3d>& before,
                   const std::vector<Eigen::Vector3d>& now, const RelativePose& rp,
                   const std::optional<Eigen::Matrix3d>& rotation, double t) const {
    const double dt = std::max(0.0, t - last_t);
    if (!rp.ok) return {};
    // The parallax left by `rotation` (the best pure rotation, or the attitude's: the essential
    // matrix's own rotation fits the noise of a turn with some translation); a step forward
    // shows it on the near points only (the floor, the walls beside).
    const Eigen::Matrix3d& turn = rotation ? *rotation : rp.rotation;
    std::vector<double> parallax;
    for (size_t i = 0; i < before.size(); ++i) {
      if (!rp.inlier_mask[i]) continue;
      parallax.push_back(std::acos(std::clamp((turn * before[i]).dot(now[i]), -1.0, 1.0)));
    }
    const size_t upper = parallax.size() * 9 / 10;
    std::nth_element(parallax.begin(), parallax.begin() + static_cast<std::ptrdiff_t>(upper),
                     parallax.end());
    if (parallax[upper] < o.bridge_min_parallax_deg * kDeg) return {};
    // The step's length: the walking speed of the frames placed by the map or a fix (a bridged
    // step must not shrink the next one); in a bridge that began with the user standing, from
    // the floor under the phone (nothing when it is not seen). Where both are known the walking
    // speed is the steadier: walls' feet and table tops can pass for the floor.
    // A resumed map's walking speed is not known yet: the floor's steps, where it shows, set it.
    double step_m = 0.0;
    bool measured = false;
    if (bridge_began_standing || speed_from_floor) {
      if (const auto floor_step = FloorStepOf(before, now, rp)) {
        step_m = std::min(floor_step->step_m, o.max_speed_mps * dt);
        measured = true;
      }
    }
    if (!measured && !bridge_began_standing) {
      step_m = std::min(pace.mps, o.max_speed_mps) * dt;
    }
    if (step_m < 0.02) return {std::nullopt, true};
    const Rigid3d pose{rp.rotation * last_pose->rotation,
                       rp.rotation * last_pose->translation + step_m * rp.translation};
    // A person keeps walking roughly the way they were going (one who stood may go anywhere).
    const Eigen::Vector3d step = CentreInFloor(pose) - CentreInFloor(*last_pose);
    const std::optional<Eigen::Vector3d> velocity = NetVelocity();
    if (velocity && velocity->norm() >= o.stand_speed_mps &&
        step.normalized().dot(velocity->normalized()) < std::cos(o.max_bridge_turn_deg * kDeg)) {
      return {};
    }
    return {pose, false, measured};
  }

  // The step's length from the floor under the phone (StepFromFloor), on the inliers of the
  // relative pose from the last pose.
  std::optional<FloorStep> FloorStepOf(const std::vector<Eigen::Vector3d>& before,
                                       const std::vector<Eigen::Vector3d>& now,
                                       const RelativePose& rp) const {
    std::vector<Eigen::Vector3d> in_before, in_now;
    for (size_t i = 0; i < before.size(); ++i) {
      if (rp.inlier_mask[i]) {
        in_before.push_back(before[i]);
        in_now.push_back(now[i]);
      }
    }
    return StepFromFloor(in_before, in_now, rp.rotation, rp.translation, DownInCam(*last_pose),
                         CentreInFloor(*last_pose).z(), o.floor_step);
  }

  // The rotation now_from_before of a pure turn (rotation-only RANSAC over the matches).
  std::optional<Eigen::Matrix3d> Rotated(const std::vector<Eigen::Vector3d>& before,
                                         const std::vector<Eigen::Vector3d>& now) const {
    const auto kabsch = [&](const std::vector<size_t>& use) {
      Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
      for (size_t i : use) h += before[i] * now[i].transpose();
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
      d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
      return Eigen::Matrix3d(svd.matrixV() * d * svd.matrixU().transpose());
    };
    const double cos_thr = std::cos(o.turn_inlier_deg * kDeg);
    const auto inliers_of = [&](const Eigen::Matrix3d& r) {
      std::vector<size_t> in;
      for (size_t i = 0; i < before.size(); ++i) {
        if ((r * before[i]).dot(now[i]) >= cos_thr) in.push_back(i);
      }
      return in;
    };
    std::vector<size_t> best;
    uint64_t seed = 0x9e3779b97f4a7c15ull ^ before.size();
    for (int it = 0; it < 60; ++it) {
      seed = seed * 6364136223846793005ull + 1442695040888963407ull;
      const size_t a = static_cast<size_t>((seed >> 33) % before.size());
      const size_t b = static_cast<size_t>((seed >> 13) % before.size());
      if (a == b) continue;
      std::vector<size_t> in = inliers_of(kabsch({a, b}));
      if (in.size() > best.size()) best = std::move(in);
    }
    if (static_cast<int>(best.size()) < o.min_tracked) return std::nullopt;
    best = inliers_of(kabsch(best));
    if (static_cast<int>(best.size()) < o.min_tracked) return std::nullopt;
    return kabsch(best);
  }

  PoseEstimate Relocalize(const Features& f, const KeypointGrid& grid,
                          const std::optional<Eigen::Vector3d>& gravity) {
    PoseEstimate best;
    MatchOptions mo;
    mo.max_hamming = o.max_hamming;
    int tried = 0;
    for (auto it = keyframes.rbegin(); it != keyframes.rend() && tried < o.reloc_keyframes;
         ++it, ++tried) {
      std::vector<size_t> rows;
      for (size_t i = 0; i < it->point_of.size(); ++i) {
        if (Has(it->point_of[i])) rows.push_back(i);
      }
      if (static_cast<int>(rows.size()) < o.reloc_min_inliers) continue;
      const std::vector<Match> ms = MatchFeatures(f, SelectRows(it->features, rows), mo);
      std::vector<PointMatch> pm;
      for (const Match& m : ms) {
        pm.push_back({m.query, it->point_of[rows[static_cast<size_t>(m.train)]]});
      }
      PoseEstimate e = SolvePose(f, pm, it->cam_from_floor, gravity, true, o.reloc_min_inliers);
      if (e.ok && e.inliers.size() > best.inliers.size()) best = std::move(e);
    }
    if (!best.ok) return best;
    // More points now that the pose is known.
    const std::vector<PointMatch> more =
        GuidedMatch(f, grid, best.cam_from_floor, o.search_radius_px * scale, false);
    PoseEstimate refined =
        SolvePose(f, more, best.cam_from_floor, gravity, false, o.reloc_min_inliers);
    return refined.ok && refined.inliers.size() >= best.inliers.size() ? refined : best;
  }

  // The floor under each keyframe of the bundle that is not held: the largest group of the points
  // it sees well below the horizon at one height below it (TrackerOptions, the floor's scale),
  // each to lie `phone_height` (PhoneHeight) below it.
  std::vector<BundleFloorPoint> FloorUnder(const std::vector<BundleKeyframe>& bkfs,
                                           const std::vector<size_t>& kf_of_bundle,
                                           const std::unordered_map<int64_t, size_t>& point_index,
                                           const std::optional<double>& phone_height) const {
    std::vector<BundleFloorPoint> on_floor;
    if (!(o.floor_sigma_m > 0) || !phone_height) return on_floor;
    const double min_down = std::sin(o.floor_step.min_below_horizon_deg * kDeg);
    for (size_t b = 0; b < bkfs.size(); ++b) {
      if (bkfs[b].fixed) continue;
      const Keyframe& kf = keyframes[kf_of_bundle[b]];
      const Eigen::Vector3d down = DownInCam(kf.cam_from_floor);
      const double cam_z = CentreInFloor(kf.cam_from_floor).z();
      std::vector<double> heights;
      std::vector<size_t> which;
      for (size_t j = 0; j < kf.point_of.size(); ++j) {
        if (!Has(kf.point_of[j]) || kf.rays[j].normalized().dot(down) < min_down) continue;
        const double h = cam_z - points.at(kf.point_of[j]).position.z();
        if (h < *phone_height / o.floor_band || h > *phone_height * o.floor_band) continue;
        heights.push_back(h);
        which.push_back(point_index.at(kf.point_of[j]));
      }
      const std::vector<size_t> group = FloorGroup(heights, o.floor_step.height_tolerance);
      if (static_cast<int>(group.size()) < o.floor_min_points ||
          static_cast<double>(group.size()) <
              o.floor_step.min_share * static_cast<double>(heights.size())) {
        continue;
      }
      for (size_t g : group) on_floor.push_back({b, which[g], *phone_height});
    }
    return on_floor;
  }

  void AddKeyframe(Keyframe kf, const std::vector<PointMatch>& seen) {
    for (const PointMatch& m : seen) {
      auto it = points.find(m.point);
      if (it == points.end()) continue;
      kf.point_of[static_cast<size_t>(m.keypoint)] = m.point;
      ++it->second.observations;
      it->second.descriptor = kf.features.descriptors.row(m.keypoint).clone();
    }
    kf.tracked = static_cast<int>(seen.size());
    keyframes.push_back(std::move(kf));
  }

  void RemoveObservation(Keyframe& kf, size_t i) {
    const int64_t id = kf.point_of[i];
    kf.point_of[i] = -1;
    auto it = points.find(id);
    if (it != points.end() && --it->second.observations < 2) Forget(id);
  }

  // Keyframes may still name a forgotten point: every use checks Has().
  void Forget(int64_t id) { points.erase(id); }
  bool Has(int64_t id) const { return id >= 0 && points.count(id) > 0; }
};

Tracker::Tracker(const Intrinsics& intrinsics, TrackerOptions options)
    : s_(std::make_unique<State>()) {
  s_->k = intrinsics;
  s_->o = std::move(options);
  s_->fix_bias = FixBias(s_->o.fix_bias);
  s_->heading_ref = HeadingReference(s_->o.heading_reference);
  s_->scale = std::max(0.25, intrinsics.width / 640.0);
}
Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

bool Tracker::initialized() const { return !s_->keyframes.empty(); }
bool Tracker::UsesFeatures(double t_s, bool with_attitude) const {
  return initialized() || s_->CanResume(t_s, with_attitude);
}
size_t Tracker::keyframes() const { return s_->keyframes.size(); }
size_t Tracker::points() const { return s_->points.size(); }

std::optional<double> Tracker::phone_height_m() const { return s_->PhoneHeight(); }

std::vector<MapPointView> Tracker::MaturePoints(int min_observations) const {
  const State& s = *s_;
  // The widest parallax of each point: the angle at the point between the camera it was made
  // from and each keyframe that sees it.
  std::unordered_map<int64_t, double> parallax_rad;
  for (const Keyframe& kf : s.keyframes) {
    const Eigen::Vector3d centre = CentreInFloor(kf.cam_from_floor);
    for (const int64_t id : kf.point_of) {
      const auto it = id >= 0 ? s.points.find(id) : s.points.end();
      if (it == s.points.end() || it->second.observations < min_observations) continue;
      const MapPoint& p = it->second;
      double& widest = parallax_rad[id];
      widest =
          std::max(widest, DirectionAngleDeg(p.position - p.seen_from, p.position - centre) * kDeg);
    }
  }
  std::vector<MapPointView> out;
  for (const auto& [id, p] : s.points) {
    if (p.observations < min_observations) continue;
    const auto widest = parallax_rad.find(id);
    const double depth_m = (p.position - p.seen_from).norm();
    const double depth_sigma_m = widest != parallax_rad.end() && widest->second > 0.0
                                     ? depth_m / (s.k.fx * widest->second)
                                     : std::numeric_limits<double>::infinity();
    out.push_back({id, p.position, p.seen_from, p.seen_t_s, p.seen_pixel, p.observations,
                   depth_sigma_m, p.seen_from_sigma_m,
                   (p.seen_from - p.tracked_from).head<2>().norm()});
  }
  return out;
}

TrackResult Tracker::Track(const Features& f, double t,
                           const std::optional<Eigen::Vector3d>& gravity, const Fix* fix,
                           const std::optional<Eigen::Quaterniond>& ref_from_cam) {
  State& s = *s_;
  const TrackerOptions& o = s.o;
  Lap lap;
  TrackResult r;
  const bool binary = f.binary() && f.descriptors.type() == CV_8U;
  const std::vector<Eigen::Vector3d> rays = binary ? s.Rays(f) : std::vector<Eigen::Vector3d>{};
  std::optional<State::Bridged> bridged;  // this frame's pose is bridged from the last one
  // The attitude's change since the last placed frame: cam_now_from_cam_last.
  std::optional<Eigen::Matrix3d> cam_now_from_last;
  if (ref_from_cam && s.last_attitude) {  // (set and cleared with last_pose)
    cam_now_from_last = AttitudeTurn(*s.last_attitude, *ref_from_cam).toRotationMatrix();
  }
  const auto finish = [&](TrackResult& out) {
    // The turn fallback needs the previous frame with its pose.
    s.prev_features = out.ok && binary ? f : Features();
    s.prev_rays = out.ok && binary ? rays : std::vector<Eigen::Vector3d>{};
    if (out.ok) {
      out.floor = s.floor;
      out.position_in_floor = CentreInFloor(out.cam_from_floor);
      double step = 0.0;
      if (s.last_pose) {
        step = (out.position_in_floor - CentreInFloor(*s.last_pose)).norm();
        s.distance_since_fix += step;
        // The walking speed: from frames placed by the map or a fix, and from bridged steps the
        // floor measured (a step whose length came from the walking speed must not set it).
        if ((!bridged || bridged->measured) && t > s.last_t) {
          const bool first_measured = s.speed_from_floor && !s.speed_measured;
          s.speed_measured = true;
          s.MeasureSpeed(step, t - s.last_t, first_measured);
        }
      }
      if (out.source == PoseSource::kFix) {
        s.distance_since_fix = 0.0;
        s.speed_from_floor = s.speed_measured = false;
        // A fix whose tilt the gravity reading does not confirm has its height wrong too.
        if (!gravity || DirectionAngleDeg(DownInCam(out.cam_from_floor), *gravity) <=
                            o.floor_fix_max_tilt_deg) {
          s.AddFixHeight(out.position_in_floor.z());
        }
        if (fix) s.AddHeadingFix(*fix, t, ref_from_cam, cam_now_from_last);
      } else {
        s.GrowHeadingVariance(step, bridged.has_value());
      }
      s.recent.emplace_back(t, out.position_in_floor);
      while (s.recent.size() > 2 && t - s.recent.front().first > o.stand_window_s) {
        s.recent.pop_front();
      }
      // (A resumed frame's place is a guess: no velocity from it.)
      if ((!bridged || bridged->travelled) && !out.resumed) s.velocity_known = true;
      if (ref_from_cam && !bridged && !out.resumed &&
          (out.source == PoseSource::kFix || out.source == PoseSource::kTracked)) {
        s.ref_from_floor = ref_from_cam->toRotationMatrix() * out.cam_from_floor.rotation;
        s.ref_from_floor_t = t;
      }
      // (A resumed frame and the blind frames after it show nothing of where the user went.)
      if (!out.resumed && !(bridged && bridged->blind)) s.lost_at.reset();
      s.prev_pose = s.last_pose;
      s.prev_t = s.last_t;
      s.last_pose = out.cam_from_floor;
      s.last_attitude = ref_from_cam;
      s.last_t = t;
      out.distance_since_fix_m = s.distance_since_fix;
    }
    out.track_ms = lap();
    return out;
  };
  // The map starts again from this frame's fix: after a fix's restart, or with `waiting`, the
  // fixed frame a provisional map waited with, as the first of the pair.
  const auto restart = [&](std::optional<Keyframe> waiting = std::nullopt) {
    // The user's pace outlives the map.
    const State::Pace pace = s.pace;
    s.ClearMap();
    s.pace = pace;
    s.restarted_by_fix = !waiting;
    s.pending = std::move(waiting);
    TrackResult restarted = Track(f, t, gravity, fix, ref_from_cam);
    restarted.map_restarted = true;
    return restarted;
  };
  // The fix alone places this frame; the track takes its uncertainty.
  const auto place_by_fix = [&] {
    r.ok = true;
    r.source = PoseSource::kFix;
    r.cam_from_floor = fix->cam_from_floor;
    r.position_covariance = fix->position_covariance;
    s.fix_variance =
        std::max(o.min_fix_sigma_m * o.min_fix_sigma_m, fix->position_covariance.trace() / 3.0);
  };
  if (fix && !s.keyframes.empty() && fix->floor != s.floor) s.ClearMap();
  // A map started from one fixed frame for a walking user gives way to the two fixes it waited
  // for, once a fix far enough from the first comes in time (TrackerOptions).
  if (fix && s.provisional_first && !s.keyframes.empty()) {
    if (t - s.provisional_first->t_s > o.init_window_s) {
      s.provisional_first.reset();
    } else if ((CentreInFloor(s.provisional_first->cam_from_floor) - fix->position_in_floor)
                   .norm() >= o.init_baseline_m) {
      return restart(std::move(s.provisional_first));
    }
  }

  // Starting the map: two fixed frames far enough apart.
  if (s.keyframes.empty()) {
    const bool standing = s.Standing();
    if (!fix && s.latest_fixed && binary && s.last_pose && s.prev_features.size() > 0 &&
        t - s.latest_fixed->t_s <= o.init_window_s &&
        (standing || (o.walking_restart_from_one_fix && s.restarted_by_fix &&
                      s.pace.mps > o.stand_speed_mps))) {
      // The fixes stopped before they were far enough apart and the user stands (located where
      // they stood, turning away): the last fixed frame starts the map without points, the next
      // frames are bridged from it and grow the map as the user walks. A walking user's fixes
      // come apart, so their first waits for a second; unless a fix restarted the map and the
      // fixes stop (TrackerOptions::walking_restart_from_one_fix): then that map is provisional.
      if (!standing) {
        s.provisional_first = s.pending ? std::move(s.pending) : s.latest_fixed;
      }
      Keyframe first = std::move(*s.latest_fixed);
      s.latest_fixed.reset();
      s.pending.reset();
      first.grown = true;
      s.keyframes.push_back(std::move(first));
      s.last_fix_keyframe_t = s.keyframes.back().t_s;
    } else if (!fix && binary && s.CanResume(t, ref_from_cam.has_value())) {
      // The map was lost with no points: it starts again from this frame, where the user was
      // (TrackerOptions::max_resume_s), and its next frames are bridged from it.
      const State::LostAt& at = *s.lost_at;
      const double gap = t - at.t_s;
      const Eigen::Matrix3d cam_from_floor =
          ref_from_cam->conjugate().toRotationMatrix() * *s.ref_from_floor;
      Eigen::Vector3d facing = cam_from_floor.transpose() * Eigen::Vector3d::UnitZ();
      facing.z() = 0.0;
      Eigen::Vector3d centre = at.centre;
      if (facing.norm() > 1e-6 && at.walking_speed >= o.stand_speed_mps) {
        centre += facing.normalized() * std::min(at.walking_speed, o.max_speed_mps) * gap;
      }
      r.ok = true;  // for finish's bookkeeping: the bridge's reference (not shown, below)
      r.resumed = true;
      r.cam_from_floor = CamFromFloor(cam_from_floor, centre);
      const double sigma = o.bridge_position_sigma_m + o.max_speed_mps * gap;
      r.position_covariance = Eigen::Matrix3d::Identity() * sigma * sigma;
      s.fix_variance = std::max(s.fix_variance, sigma * sigma);
      Keyframe first = s.MakeKeyframe(f, rays, t, r.cam_from_floor, r.position_covariance, gravity,
                                      ref_from_cam);
      first.grown = true;
      s.keyframes.push_back(std::move(first));
      r.keyframe = true;
      // Bridged from here: the first step any way, its length the floor's, and no turn where
      // the user stands (they walked off) nor blind frames (no velocity is known).
      s.bridging_since = t;
      s.bridge_began_standing = false;
      s.speed_from_floor = true;
      TrackResult resumed = finish(r);
      // Not shown: where the user is stays a guess until a step from here is measured.
      resumed.ok = false;
      resumed.source = PoseSource::kNone;
      resumed.failure = "TRACKING_LOST";
      return resumed;
    } else if (!fix) {
      r.failure = "NOT_INITIALIZED";
      return finish(r);
    }
  }
  if (s.keyframes.empty()) {
    // A waiting first fix too old or of another floor cannot start the map with this one.
    if (s.pending && (t - s.pending->t_s > o.init_window_s || s.floor != fix->floor)) {
      s.pending.reset();
    }
    s.floor = fix->floor;
    place_by_fix();
    if (!binary) return finish(r);
    Keyframe kf = s.MakeKeyframe(f, rays, t, fix->cam_from_floor, r.position_covariance, gravity,
                                 ref_from_cam);
    kf.prior = s.PriorOf(*fix);
    s.latest_fixed = kf;
    if (!s.pending) {
      s.pending = std::move(kf);
      return finish(r);
    }
    const double baseline =
        (CentreInFloor(s.pending->cam_from_floor) - fix->position_in_floor).norm();
    if (baseline < o.init_baseline_m) return finish(r);
    const State::Start start = s.StartPose(
        *s.pending, kf, fix->position_in_floor - CentreInFloor(s.pending->cam_from_floor));
    if (start.wait) return finish(r);
    Keyframe first = std::move(*s.pending);
    s.pending.reset();
    s.latest_fixed.reset();
    if (start.cam_from_floor) kf.PlaceAt(*start.cam_from_floor);
    const int made = s.Grow(first, kf);
    if (made < o.min_init_points) {
      s.points.clear();
      kf.point_of.assign(kf.point_of.size(), -1);
      kf.PlaceAt(fix->cam_from_floor);
      s.latest_fixed = kf;
      s.pending = std::move(kf);
      return finish(r);
    }
    first.grown = kf.grown = true;
    kf.tracked = made;
    r.cam_from_floor = kf.cam_from_floor;  // where the map has it
    s.keyframes.push_back(std::move(first));
    s.keyframes.push_back(std::move(kf));
    s.last_fix_keyframe_t = t;
    r.keyframe = true;
    r.tracked = made;
    return finish(r);
  }

  // Tracking against the map: near the predicted pose, then wider.
  const KeypointGrid grid(f, s.k.width, s.k.height, 32.0 * s.scale);
  const Rigid3d predicted = s.Predict(t);
  const double radius = o.search_radius_px * s.scale;
  PoseEstimate e;
  r.source = PoseSource::kTracked;
  if (binary) {
    e = s.SolvePose(f, s.GuidedMatch(f, grid, predicted, radius, true), predicted, gravity, false,
                    o.min_tracked);
    if (!e.ok) {
      e = s.SolvePose(f, s.GuidedMatch(f, grid, predicted, radius * o.wide_search_factor, false),
                      predicted, gravity, true, o.min_tracked);
    }
    // A pose far from where the motion model expected it is a wrong one (too few or wrong
    // matches), not a jump of the user.
    const double max_error_m =
        o.max_prediction_error_m + o.max_velocity_error_mps * std::max(0.0, t - s.last_t);
    if (e.ok && (CentreInFloor(e.cam_from_floor) - CentreInFloor(predicted)).norm() > max_error_m) {
      e = PoseEstimate();
    }
  }
  if (!e.ok && fix && !s.points.empty() && s.Unreachable(*fix, predicted, t)) {
    // A stray fix (a look-alike sign) on a frame the map cannot place: the frame goes on
    // without it, as a stray one on a tracked frame is ignored; a second one in a row that
    // agrees with it starts the map again. (From here on `fix` is what this frame may use.)
    if (s.SecondDisagreeing(*fix, t)) return restart();
    s.disagreeing_in_floor = fix->position_in_floor;
    s.disagreeing_t = t;
    r.fix_disagreed = true;
    fix = nullptr;
  }
  if (binary && !e.ok && !fix) {
    // The motion from the previous frame (for a while), else the session's own keyframes.
    // A turn is bridged for max_turn_s (its centre is a guess), or for max_standing_turn_s
    // when the user stood (the centre is where they stand); a walk for max_bridge_s from its
    // first bridged step.
    const double turning = s.bridging_since ? t - *s.bridging_since : 0.0;
    const double travelling = s.travelling_since ? t - *s.travelling_since : 0.0;
    // (Whether the user stood is decided when the bridge begins: a turn's frames keep the
    // centre where it was.)
    if (!s.bridging_since) s.bridge_began_standing = s.Standing();
    const double turn_limit_s =
        s.bridge_began_standing ? std::max(o.max_turn_s, o.max_standing_turn_s) : o.max_turn_s;
    bridged = s.Bridge(f, rays, predicted, t, cam_now_from_last);
    const double dt = std::max(0.0, t - s.last_t);
    if (bridged && (bridged->blind       ? s.blind_s + dt > o.max_blind_s
                    : bridged->travelled ? travelling > o.max_bridge_s
                                         : turning > turn_limit_s)) {
      bridged.reset();
    }
    if (bridged && ref_from_cam) {
      s.HoldBridgedHeading(bridged->cam_from_floor, t, *ref_from_cam, cam_now_from_last);
    }
    if (bridged && bridged->blind) {
      // Time with nothing in view counts against max_blind_s only: the bridge's clocks stop.
      s.blind_s += dt;
      if (s.bridging_since) *s.bridging_since += dt;
      if (s.travelling_since) *s.travelling_since += dt;
    }
    if (bridged) {
      e.ok = true;
      e.cam_from_floor = bridged->cam_from_floor;
      e.position_covariance =
          Eigen::Matrix3d::Identity() * o.bridge_position_sigma_m * o.bridge_position_sigma_m;
    } else {
      e = s.Relocalize(f, grid, gravity);
      r.source = PoseSource::kRelocalized;
    }
  }
  if (bridged) {
    if (!s.bridging_since) s.bridging_since = t;
    if (bridged->travelled && !s.travelling_since) s.travelling_since = t;
  } else if (e.ok) {
    s.bridging_since.reset();
    s.travelling_since.reset();
    s.blind_s = 0.0;
  }
  if (!e.ok) {
    if (fix && !s.points.empty() && s.fixes_off_map < o.max_fixes_off_map) {
      // The fix places the frame; the map is kept for the next (TrackerOptions).
      ++s.fixes_off_map;
      place_by_fix();
      return finish(r);
    }
    // The map is of no use here: with a fix, start again from it.
    if (fix) return restart();
    r.source = PoseSource::kNone;
    r.failure = "TRACKING_LOST";
    // The motion model restarts from the last pose when tracking comes back. A map with no
    // points (one started from a single fixed frame, lost before it grew) has nothing to
    // come back to: the next fix starts another.
    s.prev_pose.reset();
    s.velocity_known = false;
    if (s.points.empty()) {
      // (Lost again with only a resumed frame and blind ones placed since, the map keeps the
      // place and time it was resumed from: the window does not restart.)
      if (!s.lost_at && s.last_pose) {
        s.lost_at = State::LostAt{CentreInFloor(*s.last_pose), s.last_t, s.pace.mps};
      }
      s.ClearMap();
    }
    return finish(r);
  }
  for (const PointMatch& m : e.inliers) ++s.points.at(m.point).found;
  if (!bridged) s.fixes_off_map = 0;
  r.ok = true;
  r.bridged = bridged.has_value();
  r.tracked = static_cast<int>(e.inliers.size());
  r.cam_from_floor = e.cam_from_floor;

  // The track inherits the uncertainty of the fixes the map was built from, and drifts.
  r.position_covariance = e.position_covariance + s.TrackCovariance();

  bool fixed_keyframe = false;
  if (fix) {
    const Eigen::Vector3d tracked_c = CentreInFloor(e.cam_from_floor);
    const BundlePrior prior = s.PriorOf(*fix);
    const Eigen::Matrix3d sum = r.position_covariance + prior.position_covariance;
    const Eigen::Vector3d d = fix->position_in_floor - tracked_c;
    const bool agrees =
        d.norm() <= std::max(o.max_fix_disagreement_m, 3.0 * std::sqrt(sum.trace()));
    if (agrees) {
      s.disagreeing_in_floor.reset();
      // Kalman update of the position; the rotation moves by the same share. A track the
      // recent fixes keep pulling one way is that far off (FixBias): its covariance says so.
      if (const auto bias = s.fix_bias.Add(t, d.head<2>(), (sum(0, 0) + sum(1, 1)) / 2.0)) {
        const Eigen::Vector3d b(bias->x(), bias->y(), 0.0);
        r.position_covariance += b * b.transpose();
        r.fix_bias = true;
      }
      const Eigen::Matrix3d fused = r.position_covariance + prior.position_covariance;
      const Eigen::Matrix3d gain = r.position_covariance * fused.inverse();
      const Eigen::Vector3d c = tracked_c + gain * d;
      const double w = r.position_covariance.trace() / fused.trace();
      r.cam_from_floor = CamFromFloor(
          Slerp(e.cam_from_floor.rotation, fix->cam_from_floor.rotation, std::clamp(w, 0.0, 1.0)),
          c);
      r.position_covariance = (Eigen::Matrix3d::Identity() - gain) * r.position_covariance;
      s.fix_variance =
          std::max(o.min_fix_sigma_m * o.min_fix_sigma_m, r.position_covariance.trace() / 3.0);
      r.source = PoseSource::kFix;
      // The whole map moves with the correction, so that the next frames track from it.
      s.MoveMap(r.cam_from_floor.Inverse() * e.cam_from_floor);
      if (t - s.last_fix_keyframe_t >= o.fix_keyframe_interval_s) {
        Keyframe kf = s.MakeKeyframe(f, rays, t, r.cam_from_floor, r.position_covariance, gravity,
                                     ref_from_cam);
        kf.prior = prior;
        s.AddKeyframe(std::move(kf), e.inliers);
        s.last_fix_keyframe_t = t;
        fixed_keyframe = true;
        r.keyframe = true;
      }
    } else if (s.SecondDisagreeing(*fix, t)) {
      // Two fixes in a row agree with each other and not with the track: the track is wrong.
      return restart();
    } else {
      s.disagreeing_in_floor = fix->position_in_floor;
      s.disagreeing_t = t;
      r.fix_disagreed = true;
    }
  }

  // A turn's pose has a guessed centre: no keyframe (its points would be as wrong). A bridged
  // step seen in the images does make keyframes: they grow the map where it has no points.
  if (!fixed_keyframe && (!bridged || bridged->travelled)) {
    const Keyframe& last = s.keyframes.back();
    const double moved =
        (CentreInFloor(r.cam_from_floor) - CentreInFloor(last.cam_from_floor)).norm();
    const double turned_deg = AngleDeg(r.cam_from_floor.rotation, last.cam_from_floor.rotation);
    if (moved >= o.keyframe_translation_m || turned_deg >= o.keyframe_rotation_deg ||
        r.tracked < o.keyframe_tracked_share * last.tracked) {
      s.AddKeyframe(s.MakeKeyframe(f, rays, t, r.cam_from_floor, r.position_covariance, gravity,
                                   ref_from_cam),
                    e.inliers);
      r.keyframe = true;
    }
  }
  return finish(r);
}

bool Tracker::NeedsMaintenance() const {
  return std::any_of(s_->keyframes.begin(), s_->keyframes.end(),
                     [](const Keyframe& kf) { return !kf.grown; });
}

MaintenanceStats Tracker::Maintain() {
  State& s = *s_;
  const TrackerOptions& o = s.o;
  Lap lap;
  MaintenanceStats stats;
  if (!NeedsMaintenance()) return stats;
  // New points between each new keyframe and some before it: the nearest for points close by,
  // farther ones for the parallax of distant points ahead when walking forward.
  for (size_t i = 1; i < s.keyframes.size(); ++i) {
    if (s.keyframes[i].grown) continue;
    for (const size_t back : {size_t{1}, size_t{2}, size_t{3}, size_t{5}}) {
      if (back > i) break;
      stats.new_points += s.Grow(s.keyframes[i - back], s.keyframes[i]);
    }
    s.keyframes[i].grown = true;
  }
  // Oldest keyframes beyond the bound go, with their observations.
  while (static_cast<int>(s.keyframes.size()) > o.max_keyframes) {
    Keyframe& old = s.keyframes.front();
    for (size_t i = 0; i < old.point_of.size(); ++i) {
      if (s.Has(old.point_of[i])) s.RemoveObservation(old, i);
    }
    s.keyframes.pop_front();
  }

  // Local bundle adjustment: the last local_keyframes keyframes and every point they see;
  // other keyframes that see those points are held fixed.
  const size_t n = s.keyframes.size();
  const size_t first_local =
      n > static_cast<size_t>(o.local_keyframes) ? n - static_cast<size_t>(o.local_keyframes) : 0;
  std::unordered_map<int64_t, size_t> point_index;
  std::vector<int64_t> point_ids;
  for (size_t i = first_local; i < n; ++i) {
    for (int64_t id : s.keyframes[i].point_of) {
      if (s.Has(id) && !point_index.count(id)) {
        point_index.emplace(id, point_ids.size());
        point_ids.push_back(id);
      }
    }
  }
  // With two fixes or more in the window, they hold it (also its scale) and the keyframes
  // before it stay out; otherwise those keyframes are held where they are.
  const bool window_fixed =
      std::count_if(s.keyframes.begin() + static_cast<std::ptrdiff_t>(first_local),
                    s.keyframes.end(),
                    [](const Keyframe& kf) { return kf.prior.has_value(); }) >= 2;
  // The height the phone is held at: the floor's points lie that far below the keyframes, and
  // their cameras can be held at it (TrackerOptions::camera_height_sigma_m).
  const std::optional<double> phone_height = s.PhoneHeight();
  std::vector<BundleKeyframe> bkfs;
  std::vector<size_t> kf_of_bundle;
  std::vector<BundleObservation> obs;
  std::vector<std::pair<size_t, size_t>> obs_where;  // keyframe index, keypoint
  for (size_t i = window_fixed ? first_local : 0; i < n; ++i) {
    const Keyframe& kf = s.keyframes[i];
    const size_t before = obs.size();
    const size_t b = bkfs.size();
    for (size_t j = 0; j < kf.point_of.size(); ++j) {
      auto it = kf.point_of[j] >= 0 ? point_index.find(kf.point_of[j]) : point_index.end();
      if (it == point_index.end()) continue;
      obs.push_back({b, it->second, kf.rays[j].head<2>()});
      obs_where.emplace_back(i, j);
    }
    if (obs.size() == before) continue;
    BundleKeyframe bk;
    bk.cam_from_floor = kf.cam_from_floor;
    bk.fixed = i < first_local;
    bk.prior = kf.prior;
    bk.down_in_cam = kf.down_in_cam;
    bk.ref_from_cam = kf.ref_from_cam;
    bk.t_s = kf.t_s;
    bk.camera_height_m = phone_height;
    bkfs.push_back(bk);
    kf_of_bundle.push_back(i);
  }
  // The floor holds the map's scale between fixes, and agrees with them where they hold it.
  const std::vector<BundleFloorPoint> on_floor =
      s.FloorUnder(bkfs, kf_of_bundle, point_index, phone_height);
  std::vector<Eigen::Vector3d> xs;
  xs.reserve(point_ids.size());
  for (int64_t id : point_ids) xs.push_back(s.points.at(id).position);
  if (!obs.empty()) {
    BundleOptions bo;
    bo.fx = s.k.fx;
    bo.fy = s.k.fy;
    bo.huber_px = o.ba_huber_px * s.scale;
    bo.gravity_sigma_deg = o.refine.gravity_sigma_deg;
    bo.max_iterations = o.ba_iterations;
    bo.floor_sigma_m = o.floor_sigma_m;
    bo.attitude_sigma_deg = o.attitude_sigma_deg;
    bo.attitude_drift_deg_per_s = o.attitude_drift_deg_per_s;
    bo.camera_height_sigma_m = o.camera_height_sigma_m;
    const std::vector<double> errors = AdjustBundle(bkfs, xs, obs, bo, on_floor);
    // A fixed newest keyframe moves as its fix's prior pulls it, and the map around it with it:
    // so does the motion model, or the next frame, tracked against the adjusted map, would be
    // far from its guess and refused. (Other keyframes' moves are not followed: without a prior
    // they wobble by 0.1-0.3 m, and following them let the track wander;
    // docs/walk-evaluation.md.)
    if (!bkfs.empty() && kf_of_bundle.back() == n - 1 && s.keyframes[n - 1].prior) {
      s.MoveMotion(bkfs.back().cam_from_floor.Inverse() * s.keyframes[n - 1].cam_from_floor);
    }
    for (size_t b = 0; b < bkfs.size(); ++b) {
      s.keyframes[kf_of_bundle[b]].cam_from_floor = bkfs[b].cam_from_floor;
    }
    for (size_t p = 0; p < point_ids.size(); ++p) s.points.at(point_ids[p]).position = xs[p];
    // Observations the adjusted map does not explain go; points left with one view go.
    const size_t before = s.points.size();
    for (size_t i = 0; i < obs.size(); ++i) {
      if (errors[i] <= 3.0 * o.ba_huber_px * s.scale) continue;
      Keyframe& kf = s.keyframes[obs_where[i].first];
      if (s.Has(kf.point_of[obs_where[i].second])) s.RemoveObservation(kf, obs_where[i].second);
    }
    stats.culled_points += static_cast<int>(before - s.points.size());
    stats.ba_keyframes = static_cast<int>(n - first_local);
    stats.ba_points = static_cast<int>(point_ids.size());
  }
  // Points seldom found where they should be seen.
  std::vector<int64_t> rare;
  for (const auto& [id, p] : s.points) {
    if (p.projected >= 8 && p.found * 4 < p.projected) rare.push_back(id);
  }
  for (int64_t id : rare) s.Forget(id);
  stats.culled_points += static_cast<int>(rare.size());
  stats.ms = lap();
  return stats;
}

}  // namespace camnav
