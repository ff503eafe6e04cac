// Refinement of a phone's pose from 2-D/3-D correspondences with Ceres: reprojection errors
// (Huber-robust) and, when the phone gives one, its gravity reading as a prior on the tilt.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

namespace camnav {

struct PoseRefineOptions {
  double huber_px = 2.0;  // reprojection errors beyond it count linearly
  // How far (1 sigma) the phone's gravity reading may be from the truth: accelerometer noise
  // plus the hand's own acceleration.
  double gravity_sigma_deg = 1.0;
  int max_iterations = 50;

  std::optional<std::string> Check() const;
};

struct RefinedPose {
  Rigid3d cam_from_floor;
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();
  Eigen::Matrix3d position_covariance = Eigen::Matrix3d::Zero();  // m^2
  std::vector<double> errors_px;  // reprojection error of each correspondence
  double sigma_px = 0.0;          // estimated from the errors
};

// `pixels[i]` is where the phone sees `points_in_floor[i]`; `initial` must be close (PnP).
RefinedPose RefinePose(const std::vector<Eigen::Vector3d>& points_in_floor,
                       const std::vector<Eigen::Vector2d>& pixels, const Intrinsics& intrinsics,
                       const Rigid3d& initial, const std::optional<Eigen::Vector3d>& gravity_in_cam,
                       const PoseRefineOptions& options = {});

}  // namespace camnav
