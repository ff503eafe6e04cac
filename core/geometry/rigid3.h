// Rigid transforms named by the frames they map between: `cam_from_floor * point_in_floor`
// gives `point_in_cam`. Rotations are proper (det +1) 3x3 matrices.
#pragma once

#include <Eigen/Core>

namespace camnav {

struct Rigid3d {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const {
    return rotation * point + translation;
  }
  Rigid3d operator*(const Rigid3d& other) const {
    return {rotation * other.rotation, rotation * other.translation + translation};
  }
  Rigid3d Inverse() const;
};

// The camera rotation of building-format.md: yaw is the optical axis' heading on the floor
// (degrees counter-clockwise from +x), pitch how far it looks below the horizon, roll turns the
// image content clockwise, applied last. Returns cam_from_floor's rotation (OpenCV camera axes).
Eigen::Matrix3d CamFromFloorRotation(double yaw_deg, double pitch_deg, double roll_deg);

// The camera pose from its centre in the floor frame and its cam_from_floor rotation.
Rigid3d CamFromFloor(const Eigen::Matrix3d& cam_from_floor_rotation,
                     const Eigen::Vector3d& center_in_floor);
// Its inverse: the camera's centre in the floor frame.
Eigen::Vector3d CentreInFloor(const Rigid3d& cam_from_floor);

// True when `m` is a rotation within `tolerance` (orthonormal, determinant +1).
bool IsRotationMatrix(const Eigen::Matrix3d& m, double tolerance = 1e-3);

// The nearest rotation to `m` in the Frobenius norm (SVD projection).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

}  // namespace camnav
