#include "core/vo/bundle.h"

#include <cmath>

#include <Eigen/Dense>
#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/rotation.h>
#include <ceres/solver.h>

#include "core/locate/pose_costs.h"

namespace camnav {
namespace {

struct ReprojectionCost {
  Eigen::Vector2d observed;
  double fx, fy;

  template <typename T>
  bool operator()(const T* const pose, const T* const point, T* residual) const {
    T xy[2];
    ProjectNormalized(pose, point, xy);
    residual[0] = (xy[0] - T(observed.x())) * T(fx);
    residual[1] = (xy[1] - T(observed.y())) * T(fy);
    return true;
  }
};

// The centre (-R^T t) of a camera with pose parameters `pose` (angle-axis, translation).
template <typename T>
void CameraCentre(const T* const pose, T* centre) {
  const T minus_aa[3] = {-pose[0], -pose[1], -pose[2]};
  const T t[3] = {pose[3], pose[4], pose[5]};
  T rt_t[3];
  ceres::AngleAxisRotatePoint(minus_aa, t, rt_t);
  for (int i = 0; i < 3; ++i) centre[i] = -rt_t[i];
}

// The camera centre against a fix's position, whitened by its covariance.
struct PositionPriorCost {
  Eigen::Vector3d position;
  Eigen::Matrix3d sqrt_information;

  template <typename T>
  bool operator()(const T* const pose, T* residual) const {
    T d[3];
    CameraCentre(pose, d);
    for (int i = 0; i < 3; ++i) d[i] -= T(position[i]);
    for (int r = 0; r < 3; ++r) {
      residual[r] = T(sqrt_information(r, 0)) * d[0] + T(sqrt_information(r, 1)) * d[1] +
                    T(sqrt_information(r, 2)) * d[2];
    }
    return true;
  }
};

// The floor's axes seen in the camera against a fix's rotation (small angles: radians / sigma).
struct RotationPriorCost {
  Eigen::Matrix3d cam_from_floor;
  double inv_sigma_rad;

  template <typename T>
  bool operator()(const T* const pose, T* residual) const {
    for (int axis = 0; axis < 3; ++axis) {
      T v[3] = {T(0), T(0), T(0)};
      v[axis] = T(1);
      T q[3];
      ceres::AngleAxisRotatePoint(pose, v, q);
      for (int i = 0; i < 3; ++i) {
        residual[3 * axis + i] = (q[i] - T(cam_from_floor(i, axis))) * T(inv_sigma_rad);
      }
    }
    return true;
  }
};

// The camera centre's height above a point on the floor against the height the phone is held at.
struct FloorHeightCost {
  double height_m;
  double inv_sigma_m;

  template <typename T>
  bool operator()(const T* const pose, const T* const point, T* residual) const {
    T centre[3];
    CameraCentre(pose, centre);
    residual[0] = (centre[2] - point[2] - T(height_m)) * T(inv_sigma_m);
    return true;
  }
};

// The camera centre's height above the floor against the height the phone is held at.
struct CameraHeightCost {
  double height_m;
  double inv_sigma_m;

  template <typename T>
  bool operator()(const T* const pose, T* residual) const {
    T centre[3];
    CameraCentre(pose, centre);
    residual[0] = (centre[2] - T(height_m)) * T(inv_sigma_m);
    return true;
  }
};

// The relative rotation of two keyframes (cam_b_from_cam_a = R_b R_a^T) against the attitude's
// (radians / sigma, as an angle-axis vector).
struct RelativeRotationCost {
  Eigen::Quaterniond cam_b_from_cam_a;
  double inv_sigma_rad;

  template <typename T>
  bool operator()(const T* const pose_a, const T* const pose_b, T* residual) const {
    T qa[4], qb[4];  // w, x, y, z: cam_from_floor
    ceres::AngleAxisToQuaternion(pose_a, qa);
    ceres::AngleAxisToQuaternion(pose_b, qb);
    const T floor_from_cam_a[4] = {qa[0], -qa[1], -qa[2], -qa[3]};
    T b_from_a[4];
    ceres::QuaternionProduct(qb, floor_from_cam_a, b_from_a);
    const T measured_inverse[4] = {T(cam_b_from_cam_a.w()), T(-cam_b_from_cam_a.x()),
                                   T(-cam_b_from_cam_a.y()), T(-cam_b_from_cam_a.z())};
    T error[4], aa[3];
    ceres::QuaternionProduct(measured_inverse, b_from_a, error);
    ceres::QuaternionToAngleAxis(error, aa);
    for (int i = 0; i < 3; ++i) residual[i] = aa[i] * T(inv_sigma_rad);
    return true;
  }
};

}  // namespace

Eigen::Quaterniond AttitudeTurn(const Eigen::Quaterniond& ref_from_cam_a,
                                const Eigen::Quaterniond& ref_from_cam_b) {
  return (ref_from_cam_b.conjugate() * ref_from_cam_a).normalized();
}

std::vector<double> AdjustBundle(std::vector<BundleKeyframe>& keyframes,
                                 std::vector<Eigen::Vector3d>& points,
                                 const std::vector<BundleObservation>& observations,
                                 const BundleOptions& options,
                                 const std::vector<BundleFloorPoint>& floor) {
  std::vector<PoseParameters> poses;
  poses.reserve(keyframes.size());
  for (const BundleKeyframe& kf : keyframes) poses.push_back(ToPoseParameters(kf.cam_from_floor));
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::HuberLoss huber(options.huber_px);
  for (const BundleObservation& o : observations) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 6, 3>(
                                 new ReprojectionCost{o.normalized, options.fx, options.fy}),
                             &huber, poses[o.keyframe].data(), points[o.point].data());
  }
  ceres::HuberLoss sigmas_loss(2.0);  // in sigmas
  bool gauge = false;
  for (size_t i = 0; i < keyframes.size(); ++i) {
    const BundleKeyframe& kf = keyframes[i];
    if (!problem.HasParameterBlock(poses[i].data())) continue;
    if (kf.fixed) {
      problem.SetParameterBlockConstant(poses[i].data());
      gauge = true;
      continue;
    }
    if (kf.prior) {
      const Eigen::Matrix3d information = kf.prior->position_covariance.inverse();
      const Eigen::Matrix3d sqrt_information = Eigen::LLT<Eigen::Matrix3d>(information).matrixU();
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PositionPriorCost, 3, 6>(
              new PositionPriorCost{kf.prior->position_in_floor, sqrt_information}),
          nullptr, poses[i].data());
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RotationPriorCost, 9, 6>(new RotationPriorCost{
              kf.prior->cam_from_floor_rotation, 180.0 / (M_PI * kf.prior->rotation_sigma_deg)}),
          nullptr, poses[i].data());
      gauge = true;
    }
    if (kf.camera_height_m && options.camera_height_sigma_m > 0) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<CameraHeightCost, 1, 6>(
              new CameraHeightCost{*kf.camera_height_m, 1.0 / options.camera_height_sigma_m}),
          &sigmas_loss, poses[i].data());
    }
    if (kf.down_in_cam) {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GravityCost, 3, 6>(new GravityCost{
                                   *kf.down_in_cam, 180.0 / (M_PI * options.gravity_sigma_deg)}),
                               nullptr, poses[i].data());
    }
  }
  if (options.attitude_sigma_deg > 0) {
    const BundleKeyframe* last = nullptr;
    double* last_pose = nullptr;
    for (size_t i = 0; i < keyframes.size(); ++i) {
      if (!problem.HasParameterBlock(poses[i].data())) continue;
      const BundleKeyframe& kf = keyframes[i];
      if (last && last->ref_from_cam && kf.ref_from_cam && !(last->fixed && kf.fixed)) {
        const Eigen::Quaterniond cam_b_from_cam_a =
            AttitudeTurn(*last->ref_from_cam, *kf.ref_from_cam);
        const double sigma_deg = options.attitude_sigma_deg +
                                 options.attitude_drift_deg_per_s * std::abs(kf.t_s - last->t_s);
        problem.AddResidualBlock(
            new ceres::AutoDiffCostFunction<RelativeRotationCost, 3, 6, 6>(
                new RelativeRotationCost{cam_b_from_cam_a, 180.0 / (M_PI * sigma_deg)}),
            nullptr, last_pose, poses[i].data());
      }
      last = &kf;
      last_pose = poses[i].data();
    }
  }
  for (const BundleFloorPoint& f : floor) {
    if (!(options.floor_sigma_m > 0)) break;  // unused
    if (!problem.HasParameterBlock(poses[f.keyframe].data()) ||
        !problem.HasParameterBlock(points[f.point].data())) {
      continue;
    }
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<FloorHeightCost, 1, 6, 3>(
                                 new FloorHeightCost{f.height_m, 1.0 / options.floor_sigma_m}),
                             &sigmas_loss, poses[f.keyframe].data(), points[f.point].data());
  }
  if (!gauge) {
    for (size_t i = 0; i < keyframes.size(); ++i) {
      if (problem.HasParameterBlock(poses[i].data())) {
        problem.SetParameterBlockConstant(poses[i].data());
        break;
      }
    }
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_SCHUR;
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  for (size_t i = 0; i < keyframes.size(); ++i) {
    if (!keyframes[i].fixed) keyframes[i].cam_from_floor = FromPoseParameters(poses[i].data());
  }
  std::vector<double> errors;
  errors.reserve(observations.size());
  for (const BundleObservation& o : observations) {
    const Eigen::Vector3d q = keyframes[o.keyframe].cam_from_floor * points[o.point];
    if (q.z() <= 1e-6) {
      errors.push_back(1e9);
      continue;
    }
    const Eigen::Vector2d d = q.head<2>() / q.z() - o.normalized;
    errors.push_back(std::hypot(d.x() * options.fx, d.y() * options.fy));
  }
  return errors;
}

}  // namespace camnav
