// The Ceres cost of a gravity reading on a pose (angle-axis of cam_from_floor first): the
// floor's down direction seen in the camera against the measured one, in radians / sigma.
// Shared by the pose refinement and the odometry's bundle adjustment; include in .cc files only.
#pragma once

#include <Eigen/Core>
#include <ceres/rotation.h>

namespace camnav {

struct GravityCost {
  Eigen::Vector3d down_in_cam;  // unit
  double inv_sigma_rad;

  template <typename T>
  bool operator()(const T* const pose, T* residual) const {
    const T down[3] = {T(0), T(0), T(-1)};
    T q[3];
    ceres::AngleAxisRotatePoint(pose, down, q);
    for (int i = 0; i < 3; ++i) residual[i] = (q[i] - T(down_in_cam[i])) * T(inv_sigma_rad);
    return true;
  }
};

}  // namespace camnav
