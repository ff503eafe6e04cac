// Local bundle adjustment (Ceres): keyframe poses and map points from their observations, with
// the fixes as pose priors and the gravity readings as tilt priors.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/geometry/rigid3.h"

namespace camnav {

struct BundlePrior {
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();
  Eigen::Matrix3d position_covariance = Eigen::Matrix3d::Identity();  // m^2
  Eigen::Matrix3d cam_from_floor_rotation = Eigen::Matrix3d::Identity();
  double rotation_sigma_deg = 3.0;
};

struct BundleKeyframe {
  Rigid3d cam_from_floor;
  bool fixed = false;  // held where it is (outside the local window)
  std::optional<BundlePrior> prior;
  std::optional<Eigen::Vector3d> down_in_cam;  // unit, from the gravity reading
  // The phone's attitude (against a reference of its own, any heading) and the capture time: the
  // turn between consecutive keyframes that both have one is a prior on their relative rotation.
  std::optional<Eigen::Quaterniond> ref_from_cam;
  double t_s = 0.0;
  // The height above the floor the phone is held at: a prior on the camera centre's height
  // (BundleOptions::camera_height_sigma_m; as every prior, none on a fixed keyframe).
  std::optional<double> camera_height_m;
};

struct BundleObservation {
  size_t keyframe = 0;
  size_t point = 0;
  Eigen::Vector2d normalized = Eigen::Vector2d::Zero();  // undistorted, z = 1
};

// A point taken to lie on the floor under a keyframe, with the keyframe's camera height_m above
// it: the floor gives the map its scale where no fix does.
struct BundleFloorPoint {
  size_t keyframe = 0;
  size_t point = 0;
  double height_m = 0.0;
};

struct BundleOptions {
  double fx = 500.0, fy = 500.0;  // to state errors in pixels
  double huber_px = 2.0;
  double gravity_sigma_deg = 1.0;
  // The height of a keyframe's camera above a point on the floor (BundleFloorPoint), to within
  // this (1 sigma; a Huber loss at 2 sigma: some such points are not on the floor; 0: unused).
  double floor_sigma_m = 0.1;
  // The attitude's turn between consecutive keyframes, to within attitude_sigma_deg +
  // attitude_drift_deg_per_s x the time between them (1 sigma; 0: unused).
  double attitude_sigma_deg = 0.0;
  double attitude_drift_deg_per_s = 0.5;
  // A keyframe's camera_height_m, to within this (1 sigma; a Huber loss at 2 sigma: a user may
  // lift the phone; 0: unused).
  double camera_height_sigma_m = 0.0;
  int max_iterations = 10;
};

// The turn from camera a to camera b that the phone's attitude (ref_from_cam) says at each:
// cam_b_from_cam_a, whatever heading the attitude's reference has.
Eigen::Quaterniond AttitudeTurn(const Eigen::Quaterniond& ref_from_cam_a,
                                const Eigen::Quaterniond& ref_from_cam_b);

// Refines the keyframes (those not fixed) and all points in place, `floor` holding the points on
// the floor at their height below their keyframes. When no keyframe is fixed or has a prior, the
// first is held to fix the gauge. Returns each observation's reprojection error in pixels after the
// adjustment.
std::vector<double> AdjustBundle(std::vector<BundleKeyframe>& keyframes,
                                 std::vector<Eigen::Vector3d>& points_in_floor,
                                 const std::vector<BundleObservation>& observations,
                                 const BundleOptions& options,
                                 const std::vector<BundleFloorPoint>& floor = {});

}  // namespace camnav
