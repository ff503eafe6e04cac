#include "core/geometry/rigid3.h"

#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace camnav {

Rigid3d Rigid3d::Inverse() const {
  const Eigen::Matrix3d r_t = rotation.transpose();
  return {r_t, -(r_t * translation)};
}

Eigen::Matrix3d CamFromFloorRotation(double yaw_deg, double pitch_deg, double roll_deg) {
  const double y = yaw_deg * M_PI / 180.0;
  const double p = pitch_deg * M_PI / 180.0;
  const double roll = roll_deg * M_PI / 180.0;
  const Eigen::Vector3d f(std::cos(p) * std::cos(y), std::cos(p) * std::sin(y), -std::sin(p));
  const Eigen::Vector3d r(std::sin(y), -std::cos(y), 0.0);
  const Eigen::Vector3d d = f.cross(r);
  Eigen::Matrix3d no_roll;
  no_roll.row(0) = r.transpose();
  no_roll.row(1) = d.transpose();
  no_roll.row(2) = f.transpose();
  // Rolling by +roll maps image right (+x) towards image down (+y): content turns clockwise.
  const Eigen::Matrix3d roll_in_cam =
      Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return roll_in_cam * no_roll;
}

Rigid3d CamFromFloor(const Eigen::Matrix3d& cam_from_floor_rotation,
                     const Eigen::Vector3d& center_in_floor) {
  return {cam_from_floor_rotation, -(cam_from_floor_rotation * center_in_floor)};
}

Eigen::Vector3d CentreInFloor(const Rigid3d& cam_from_floor) {
  return -(cam_from_floor.rotation.transpose() * cam_from_floor.translation);
}

bool IsRotationMatrix(const Eigen::Matrix3d& m, double tolerance) {
  if (!m.allFinite()) return false;
  const double orthonormal_error = (m * m.transpose() - Eigen::Matrix3d::Identity()).norm();
  return orthonormal_error <= tolerance && std::abs(m.determinant() - 1.0) <= tolerance;
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

}  // namespace camnav
