#include "core/locate/pose_refine.h"

#include <cmath>

#include <Eigen/Dense>
#include <ceres/autodiff_cost_function.h>
#include <ceres/crs_matrix.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/rotation.h>
#include <ceres/solver.h>

#include "core/locate/pose_costs.h"

namespace camnav {
namespace {

// Reprojection error in pixels of one point, compared in undistorted normalised coordinates
// scaled by the focal lengths (distortion is removed from the observation once).
struct ReprojectionCost {
  Eigen::Vector3d point;
  Eigen::Vector2d observed;  // normalised (z = 1)
  double fx, fy;
  const double* weight;  // 1 / sigma_px, shared

  template <typename T>
  bool operator()(const T* const pose, T* residual) const {
    const T p[3] = {T(point.x()), T(point.y()), T(point.z())};
    T xy[2];
    ProjectNormalized(pose, p, xy);
    residual[0] = (xy[0] - T(observed.x())) * T(fx * *weight);
    residual[1] = (xy[1] - T(observed.y())) * T(fy * *weight);
    return true;
  }
};

Eigen::Vector3d Centre(const double* pose) { return CentreInFloor(FromPoseParameters(pose)); }

}  // namespace

std::optional<std::string> PoseRefineOptions::Check() const {
  if (!(huber_px > 0)) return "huber_px must be > 0";
  if (!(gravity_sigma_deg > 0)) return "gravity_sigma_deg must be > 0";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  return std::nullopt;
}

RefinedPose RefinePose(const std::vector<Eigen::Vector3d>& points,
                       const std::vector<Eigen::Vector2d>& pixels, const Intrinsics& k,
                       const Rigid3d& initial, const std::optional<Eigen::Vector3d>& gravity,
                       const PoseRefineOptions& options) {
  PoseParameters parameters = ToPoseParameters(initial);
  double* pose = parameters.data();
  double weight = 1.0;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::HuberLoss huber(options.huber_px);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d ray = RayThroughPixel(k, pixels[i]);
    auto* cost = new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 6>(
        new ReprojectionCost{points[i], ray.head<2>(), k.fx, k.fy, &weight});
    problem.AddResidualBlock(cost, &huber, pose);
  }
  if (gravity && gravity->norm() > 0) {
    const double inv_sigma = 1.0 / (options.gravity_sigma_deg * M_PI / 180.0);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<GravityCost, 3, 6>(
                                 new GravityCost{gravity->normalized(), inv_sigma}),
                             nullptr, pose);
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  RefinedPose out;
  // Twice: the second time the pixels are weighted by the noise the first solution shows, so
  // that they and the gravity prior count for what they are worth.
  for (int round = 0; round < 2; ++round) {
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    out.cam_from_floor = FromPoseParameters(pose);
    out.errors_px.clear();
    double sum2 = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      const auto p = ProjectToPixel(k, out.cam_from_floor * points[i]);
      const double e = p ? (*p - pixels[i]).norm() : 1e9;
      out.errors_px.push_back(e);
      sum2 += std::min(e * e, 4 * options.huber_px * options.huber_px);
    }
    const double dof = std::max(1.0, 2.0 * static_cast<double>(points.size()) - 6.0);
    out.sigma_px = std::max(0.1, std::sqrt(sum2 / dof));
    weight = 1.0 / out.sigma_px;
  }
  // Covariance of the parameters from the whitened Jacobian, then of the centre.
  ceres::Problem::EvaluateOptions eval;
  eval.apply_loss_function = false;
  ceres::CRSMatrix crs;
  problem.Evaluate(eval, nullptr, nullptr, nullptr, &crs);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int idx = crs.rows[static_cast<size_t>(row)]; idx < crs.rows[static_cast<size_t>(row) + 1];
         ++idx) {
      j(row, crs.cols[static_cast<size_t>(idx)]) = crs.values[static_cast<size_t>(idx)];
    }
  }
  const Eigen::Matrix<double, 6, 6> cov =
      (j.transpose() * j).completeOrthogonalDecomposition().pseudoInverse();
  Eigen::Matrix<double, 3, 6> jc;
  for (int c = 0; c < 6; ++c) {
    double plus[6], minus[6];
    for (int i = 0; i < 6; ++i) plus[i] = minus[i] = pose[i];
    plus[c] += 1e-6;
    minus[c] -= 1e-6;
    jc.col(c) = (Centre(plus) - Centre(minus)) / 2e-6;
  }
  out.position_in_floor = Centre(pose);
  out.position_covariance = jc * cov * jc.transpose();
  return out;
}

}  // namespace camnav
