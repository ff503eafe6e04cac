// Relative pose of two cameras with different intrinsics from matched pixels (iSAT section 4.2):
// pixels are undistorted and normalised with each camera's own intrinsics, the essential matrix
// is found by RANSAC (5-point), decomposed by SVD with the cheirality check, then refined on its
// inliers by minimising the Sampson error.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/camera.h"

namespace camnav {

struct RelativePoseOptions {
  double ransac_threshold_px = 1.0;  // epipolar distance, in pixels of the mean focal length
  double confidence = 0.9999;
  int max_iterations = 10000;
  int min_inliers = 15;
  bool refine = true;  // Sampson-error refinement of R, t on the RANSAC inliers
  // RANSAC runs on the matches in this many orders (the first as given, the others shuffled with
  // fixed seeds, so the result is repeatable), each refined; the pose kept is the one with the
  // lowest truncated squared Sampson error over all matches, truncated at half the threshold.
  // A wide baseline over a near-planar scene has several poses that each explain about as many
  // matches at the threshold; the tighter score tells the right one (and, unlike the inlier
  // count, does not reward matches that only just fit). When the first run finds no pose, the
  // others are not run.
  int ransac_restarts = 1;

  std::optional<std::string> Check() const;
};

struct RelativePose {
  bool ok = false;
  std::string failure;  // TOO_FEW_MATCHES, NO_ESSENTIAL_MATRIX, TOO_FEW_INLIERS, BAD_OPTIONS
  std::string message;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // cam2_from_cam1
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();   // unit length, cam2 frame
  int matches = 0;
  int inliers = 0;
  std::vector<bool> inlier_mask;
  double median_error_px = 0.0;  // Sampson distance of the inliers, in pixels
  // Covariance of (rotation, translation) in the coordinates of PerturbRelativePose, from the
  // inliers' Sampson errors (normalised image units); zero when there are too few.
  Eigen::Matrix<double, 5, 5> covariance = Eigen::Matrix<double, 5, 5>::Zero();
};

// The pose moved by `delta` in its tangent space: a small rotation (angle-axis, delta[0..2])
// applied on the left, and the unit translation moved along two directions orthogonal to it
// (delta[3], delta[4]), then normalised.
void PerturbRelativePose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation,
                         const Eigen::Matrix<double, 5, 1>& delta, Eigen::Matrix3d& rotation_out,
                         Eigen::Vector3d& translation_out);

// point_in_cam2 = rotation * point_in_cam1 + s * translation for some s > 0.
RelativePose EstimateRelativePose(const std::vector<Eigen::Vector2d>& pixels1, const Intrinsics& k1,
                                  const std::vector<Eigen::Vector2d>& pixels2, const Intrinsics& k2,
                                  const RelativePoseOptions& options = {});

// The direction of travel between two views whose rotation cam2_from_cam1 is known (from a
// gyroscope): each correspondence puts it in the plane of rotation * x1 and x2, so two give it;
// RANSAC over pairs (options' threshold, confidence and iterations), least squares on the
// inliers, the sign that puts most of them in front of both cameras. Needs parallax: without it
// every direction fits. `rotation` of the result is the given one; no covariance.
RelativePose EstimateTranslationGivenRotation(const std::vector<Eigen::Vector2d>& pixels1,
                                              const Intrinsics& k1,
                                              const std::vector<Eigen::Vector2d>& pixels2,
                                              const Intrinsics& k2, const Eigen::Matrix3d& rotation,
                                              const RelativePoseOptions& options = {});

// Levenberg-Marquardt on the Sampson errors of normalised correspondences (x1[i], x2[i], z = 1)
// over the rotation and the translation's direction, from the given pose.
void RefineRelativePose(const std::vector<Eigen::Vector3d>& x1,
                        const std::vector<Eigen::Vector3d>& x2, Eigen::Matrix3d& rotation,
                        Eigen::Vector3d& translation);

// The pose's covariance in PerturbRelativePose's coordinates from the Sampson errors of
// normalised inlier correspondences; zero for 5 or fewer.
Eigen::Matrix<double, 5, 5> RelativePoseCovariance(const std::vector<Eigen::Vector3d>& x1,
                                                   const std::vector<Eigen::Vector3d>& x2,
                                                   const Eigen::Matrix3d& rotation,
                                                   const Eigen::Vector3d& translation);

// Sampson distance of a normalised correspondence under E (first-order geometric error).
double SampsonDistance(const Eigen::Matrix3d& essential, const Eigen::Vector3d& x1,
                       const Eigen::Vector3d& x2);

Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

// Angle in degrees between two rotations, and between two directions.
double RotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);
double DirectionAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace camnav
