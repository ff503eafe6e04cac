// What the Ceres problems over camera poses share (the pose refinement and the odometry's bundle
// adjustment): a pose as 6 parameters (angle-axis of cam_from_floor, then its translation), the
// projection of a floor point to normalised camera coordinates, and the cost of a gravity
// reading. Include in .cc files only.
#pragma once

#include <array>

#include <Eigen/Core>
#include <ceres/rotation.h>

#include "core/geometry/rigid3.h"

namespace camnav {

using PoseParameters = std::array<double, 6>;

inline PoseParameters ToPoseParameters(const Rigid3d& cam_from_floor) {
  PoseParameters p{};
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r = cam_from_floor.rotation;
  ceres::RotationMatrixToAngleAxis(ceres::RowMajorAdapter3x3(r.data()), p.data());
  for (int i = 0; i < 3; ++i) p[static_cast<size_t>(3 + i)] = cam_from_floor.translation[i];
  return p;
}

inline Rigid3d FromPoseParameters(const double* p) {
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> r;
  ceres::AngleAxisToRotationMatrix(p, ceres::RowMajorAdapter3x3(r.data()));
  return {r, Eigen::Vector3d(p[3], p[4], p[5])};
}

// `point_in_floor` seen through `pose`, in normalised coordinates (z = 1); points behind the
// camera are clamped to just in front of it.
template <typename T>
void ProjectNormalized(const T* pose, const T* point_in_floor, T* xy) {
  T q[3];
  ceres::AngleAxisRotatePoint(pose, point_in_floor, q);
  q[0] += pose[3];
  q[1] += pose[4];
  q[2] += pose[5];
  if (q[2] <= T(1e-9)) q[2] = T(1e-9);
  xy[0] = q[0] / q[2];
  xy[1] = q[1] / q[2];
}

// The floor's down direction seen in the camera against the measured one, in radians / sigma.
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
