// The heading the phone's attitude gives, tied to the floor by the fixes. A gyroscope's
// attitude (a game rotation vector) turns with the phone to a fraction of a degree from frame to
// frame, but its heading is against a reference of its own, which drifts at a steady rate (the
// gyroscope's bias, up to a fraction of a degree a second). Each fix gives the camera's heading
// on the floor; against the attitude's heading at the same frame it measures the offset between
// the two references (floor_from_ref, a turn about the vertical). The offsets of the recent
// fixes, fitted as a line in time (the offset and its drift rate, the rate held near zero by a
// prior), give the floor's heading of any later frame from its attitude, with an uncertainty
// that grows with the time since the fixes. A map's heading drifts with the distance walked and
// can turn away with a passer-by; this one drifts only with the gyroscope.
#pragma once

#include <deque>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace camnav {

struct HeadingReferenceOptions {
  // The fixes fitted: those of the last window_s seconds (0: no reference is kept).
  double window_s = 60.0;
  // A fix's heading (1 sigma, degrees).
  double fix_sigma_deg = 0.5;
  // The prior on the attitude's heading drift rate (1 sigma, degrees a second).
  double rate_sigma_deg_s = 0.3;
  // A fix farther than this from the line the others fit is left out (a sign's pose found
  // turned, the attitude's glitch), degrees.
  double outlier_deg = 3.0;

  std::optional<std::string> Check() const;
};

struct HeadingPrediction {
  double floor_from_ref_yaw_rad = 0.0;  // the turn about the vertical from the attitude's frame
  double sigma_rad = 0.0;               // its uncertainty (1 sigma)

  // The camera's rotation on the floor from an attitude reading (ref_from_cam).
  Eigen::Matrix3d FloorFromCam(const Eigen::Quaterniond& ref_from_cam) const;
};

// The turn about the vertical of a rotation between two gravity-aligned frames (z up).
double YawRad(const Eigen::Matrix3d& rotation);

// What a fix gives HeadingReference::Add: its camera's rotation on the floor (as
// cam_from_floor's) times the attitude's inverse at the same frame.
Eigen::Matrix3d FloorFromRef(const Eigen::Matrix3d& cam_from_floor_rotation,
                             const Eigen::Quaterniond& ref_from_cam);

class HeadingReference {
 public:
  explicit HeadingReference(HeadingReferenceOptions options = {}) : o_(options) {}

  // A fix at `t_s`: floor_from_ref is its camera's rotation on the floor times the attitude's
  // inverse at the same frame.
  void Add(double t_s, const Eigen::Matrix3d& floor_from_ref);
  // The offset at `t_s` from the fixes so far; none before the first (or with window_s 0).
  std::optional<HeadingPrediction> Predict(double t_s) const;
  size_t fixes() const { return fixes_.size(); }
  size_t inliers() const { return fit_ ? fit_->inliers : 0; }
  void Clear();

 private:
  struct Sample {
    double t_s;
    double yaw_rad;  // unwrapped against the newest
  };
  struct Fit {
    double t0_s;                 // the newest fix's time
    double yaw0_rad;             // the offset there
    double rate_rad_s;           // its drift
    Eigen::Matrix2d covariance;  // of (offset at t0, rate)
    size_t inliers;
  };
  void Refit();

  HeadingReferenceOptions o_;
  std::deque<Sample> fixes_;
  std::optional<Fit> fit_;
};

}  // namespace camnav
