#include "core/geometry/two_view.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/geometry/median.h"

namespace camnav {
namespace {

Eigen::VectorXd SampsonResiduals(const std::vector<Eigen::Vector3d>& x1,
                                 const std::vector<Eigen::Vector3d>& x2, const Eigen::Matrix3d& r,
                                 const Eigen::Vector3d& t) {
  const Eigen::Matrix3d e = Skew(t) * r;
  Eigen::VectorXd res(static_cast<Eigen::Index>(x1.size()));
  for (size_t i = 0; i < x1.size(); ++i) {
    res[static_cast<Eigen::Index>(i)] = SampsonDistance(e, x1[i], x2[i]);
  }
  return res;
}

// Forward-difference Jacobian of the Sampson residuals in PerturbRelativePose's coordinates.
Eigen::MatrixXd SampsonJacobian(const std::vector<Eigen::Vector3d>& x1,
                                const std::vector<Eigen::Vector3d>& x2, const Eigen::Matrix3d& r,
                                const Eigen::Vector3d& t, const Eigen::VectorXd& res) {
  const double h = 1e-7;
  Eigen::MatrixXd jac(res.size(), 5);
  for (int k = 0; k < 5; ++k) {
    Eigen::Matrix<double, 5, 1> delta = Eigen::Matrix<double, 5, 1>::Zero();
    delta[k] = h;
    Eigen::Matrix3d rk;
    Eigen::Vector3d tk;
    PerturbRelativePose(r, t, delta, rk, tk);
    jac.col(k) = (SampsonResiduals(x1, x2, rk, tk) - res) / h;
  }
  return jac;
}

}  // namespace

void RefineRelativePose(const std::vector<Eigen::Vector3d>& x1,
                        const std::vector<Eigen::Vector3d>& x2, Eigen::Matrix3d& rotation,
                        Eigen::Vector3d& translation) {
  double lambda = 1e-3;
  Eigen::VectorXd res = SampsonResiduals(x1, x2, rotation, translation);
  double cost = res.squaredNorm();
  for (int iter = 0; iter < 30; ++iter) {
    const Eigen::MatrixXd jac = SampsonJacobian(x1, x2, rotation, translation, res);
    const Eigen::MatrixXd jtj = jac.transpose() * jac;
    const Eigen::VectorXd jtr = jac.transpose() * res;
    bool accepted = false;
    double decrease = 0.0;
    for (int tries = 0; tries < 10 && !accepted; ++tries) {
      Eigen::MatrixXd a = jtj;
      a.diagonal() *= (1.0 + lambda);
      const Eigen::Matrix<double, 5, 1> step = a.ldlt().solve(-jtr);
      Eigen::Matrix3d r;
      Eigen::Vector3d t;
      PerturbRelativePose(rotation, translation, step, r, t);
      const Eigen::VectorXd new_res = SampsonResiduals(x1, x2, r, t);
      const double new_cost = new_res.squaredNorm();
      if (new_cost < cost) {
        rotation = r;
        translation = t;
        res = new_res;
        decrease = cost - new_cost;
        cost = new_cost;
        lambda = std::max(1e-9, lambda / 10);
        accepted = true;
      } else {
        lambda *= 10;
      }
    }
    if (!accepted || decrease <= 1e-10 * cost) return;
  }
}

Eigen::Matrix<double, 5, 5> RelativePoseCovariance(const std::vector<Eigen::Vector3d>& x1,
                                                   const std::vector<Eigen::Vector3d>& x2,
                                                   const Eigen::Matrix3d& rotation,
                                                   const Eigen::Vector3d& translation) {
  if (x1.size() <= 5) return Eigen::Matrix<double, 5, 5>::Zero();
  // sigma^2 (J^T J)^-1 with sigma^2 from the residuals (5 parameters).
  const Eigen::VectorXd res = SampsonResiduals(x1, x2, rotation, translation);
  const Eigen::MatrixXd jac = SampsonJacobian(x1, x2, rotation, translation, res);
  const double sigma2 = res.squaredNorm() / static_cast<double>(x1.size() - 5);
  const Eigen::Matrix<double, 5, 5> jtj = jac.transpose() * jac;
  return sigma2 * jtj.completeOrthogonalDecomposition().pseudoInverse();
}

std::optional<std::string> RelativePoseOptions::Check() const {
  if (!(ransac_threshold_px > 0)) return "ransac_threshold_px must be > 0";
  if (!(confidence > 0 && confidence < 1)) return "confidence must be in (0, 1)";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (min_inliers < 5) return "min_inliers must be >= 5";
  if (ransac_restarts < 1 || ransac_restarts > 64) return "ransac_restarts must be in [1, 64]";
  return std::nullopt;
}

void PerturbRelativePose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation,
                         const Eigen::Matrix<double, 5, 1>& delta, Eigen::Matrix3d& rotation_out,
                         Eigen::Vector3d& translation_out) {
  const Eigen::Vector3d w = delta.head<3>();
  rotation_out = (w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix()
                               : Eigen::Matrix3d::Identity()) *
                 rotation;
  const Eigen::Vector3d b1 = translation.unitOrthogonal();
  const Eigen::Vector3d b2 = translation.cross(b1);
  translation_out = (translation + delta[3] * b1 + delta[4] * b2).normalized();
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

double SampsonDistance(const Eigen::Matrix3d& e, const Eigen::Vector3d& x1,
                       const Eigen::Vector3d& x2) {
  const Eigen::Vector3d ex1 = e * x1;
  const Eigen::Vector3d etx2 = e.transpose() * x2;
  const double num = x2.dot(ex1);
  const double den =
      ex1.x() * ex1.x() + ex1.y() * ex1.y() + etx2.x() * etx2.x() + etx2.y() * etx2.y();
  return den > 0 ? num / std::sqrt(den) : 0.0;
}

double RotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  // atan2 of the sine and cosine, not acos of the cosine: near 0 the cosine of rotations read
  // from a file with a few digits can pass 1, and acos loses small angles.
  const Eigen::Matrix3d r = a.transpose() * b;
  const Eigen::Vector3d axis(r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1));
  return std::atan2(0.5 * axis.norm(), 0.5 * (r.trace() - 1.0)) * 180.0 / M_PI;
}

double DirectionAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

namespace {

// One RANSAC run on the matches in an order shuffled by `seed` (0: as given), the pose
// decomposed with the cheirality check and refined.
struct PoseCandidate {
  bool ok = false;
  std::string failure, message;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  std::vector<bool> inlier_mask;
  int inliers = 0;
  double score = 0.0;
};

PoseCandidate RansacAndRefine(const std::vector<Eigen::Vector3d>& x1,
                              const std::vector<Eigen::Vector3d>& x2, double threshold,
                              const RelativePoseOptions& options, uint64_t seed) {
  PoseCandidate out;
  std::vector<size_t> order(x1.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  if (seed != 0) {
    cv::RNG rng(seed);
    for (size_t i = order.size(); i > 1; --i) {
      std::swap(order[i - 1], order[static_cast<size_t>(rng.uniform(0, static_cast<int>(i)))]);
    }
  }
  std::vector<cv::Point2d> n1, n2;
  for (size_t i : order) {
    n1.emplace_back(x1[i].x(), x1[i].y());
    n2.emplace_back(x2[i].x(), x2[i].y());
  }
  cv::Mat mask;
  const cv::Mat e =
      cv::findEssentialMat(n1, n2, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, options.confidence,
                           threshold, options.max_iterations, mask);
  if (e.rows != 3 || e.cols != 3) {
    // Several solutions stacked (3k x 3) happen only for degenerate sets; take none.
    out.failure = "NO_ESSENTIAL_MATRIX";
    out.message = "RANSAC found no essential matrix";
    return out;
  }
  cv::Mat r_cv, t_cv;
  int good = cv::recoverPose(e, n1, n2, cv::Mat::eye(3, 3, CV_64F), r_cv, t_cv, mask);
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(r_cv, r);
  cv::cv2eigen(t_cv, t);
  std::vector<Eigen::Vector3d> in1, in2;
  out.inlier_mask.assign(x1.size(), false);
  for (size_t k = 0; k < order.size(); ++k) {
    if (mask.at<uint8_t>(static_cast<int>(k))) {
      out.inlier_mask[order[k]] = true;
      in1.push_back(x1[order[k]]);
      in2.push_back(x2[order[k]]);
    }
  }
  if (good < options.min_inliers) {
    out.failure = "TOO_FEW_INLIERS";
    out.message = std::to_string(good) + " inliers in front of both cameras, at least " +
                  std::to_string(options.min_inliers) + " needed";
    return out;
  }
  if (options.refine) {
    // Refine, then take again every match the refined model explains, a few times: RANSAC's
    // model is only as good as its best minimal sample.
    for (int round = 0; round < 3; ++round) {
      RefineRelativePose(in1, in2, r, t);
      const Eigen::Matrix3d e_refined = Skew(t) * r;
      in1.clear();
      in2.clear();
      for (size_t i = 0; i < x1.size(); ++i) {
        out.inlier_mask[i] = std::abs(SampsonDistance(e_refined, x1[i], x2[i])) < threshold;
        if (out.inlier_mask[i]) {
          in1.push_back(x1[i]);
          in2.push_back(x2[i]);
        }
      }
      if (static_cast<int>(in1.size()) < options.min_inliers) break;
    }
    good = static_cast<int>(in1.size());
  }
  out.ok = true;
  out.rotation = r;
  out.translation = t;
  out.inliers = good;
  return out;
}

// Sum over all matches of the squared Sampson distance, each capped at cap^2 (MSAC's score).
double TruncatedCost(const std::vector<Eigen::Vector3d>& x1, const std::vector<Eigen::Vector3d>& x2,
                     const PoseCandidate& c, double cap) {
  return SampsonResiduals(x1, x2, c.rotation, c.translation).array().square().min(cap * cap).sum();
}

}  // namespace

RelativePose EstimateRelativePose(const std::vector<Eigen::Vector2d>& pixels1, const Intrinsics& k1,
                                  const std::vector<Eigen::Vector2d>& pixels2, const Intrinsics& k2,
                                  const RelativePoseOptions& options) {
  RelativePose out;
  out.matches = static_cast<int>(std::min(pixels1.size(), pixels2.size()));
  if (const auto bad = options.Check()) {
    out.failure = "BAD_OPTIONS";
    out.message = *bad;
    return out;
  }
  if (pixels1.size() != pixels2.size() || out.matches < std::max(5, options.min_inliers)) {
    out.failure = "TOO_FEW_MATCHES";
    out.message = std::to_string(out.matches) + " matches, at least " +
                  std::to_string(std::max(5, options.min_inliers)) + " needed";
    return out;
  }
  std::vector<Eigen::Vector3d> x1, x2;
  for (size_t i = 0; i < pixels1.size(); ++i) {
    x1.push_back(RayThroughPixel(k1, pixels1[i]));
    x2.push_back(RayThroughPixel(k2, pixels2[i]));
  }
  const double focal = 0.25 * (k1.fx + k1.fy + k2.fx + k2.fy);
  const double threshold = options.ransac_threshold_px / focal;
  // The first run as the matches come; a set it finds no pose in is not worth the others' time
  // (each would run to max_iterations).
  PoseCandidate best = RansacAndRefine(x1, x2, threshold, options, 0);
  if (!best.ok) {
    out.failure = best.failure;
    out.message = best.message;
    out.inlier_mask = std::move(best.inlier_mask);
    return out;
  }
  const double cap = 0.5 * threshold;
  if (options.ransac_restarts > 1) best.score = TruncatedCost(x1, x2, best, cap);
  for (int restart = 1; restart < options.ransac_restarts; ++restart) {
    PoseCandidate c = RansacAndRefine(x1, x2, threshold, options, static_cast<uint64_t>(restart));
    if (!c.ok) continue;
    c.score = TruncatedCost(x1, x2, c, cap);
    if (c.score < best.score) best = std::move(c);
  }
  const Eigen::Matrix3d r = best.rotation;
  const Eigen::Vector3d t = best.translation;
  out.inlier_mask = std::move(best.inlier_mask);
  std::vector<Eigen::Vector3d> in1, in2;
  for (size_t i = 0; i < x1.size(); ++i) {
    if (out.inlier_mask[i]) {
      in1.push_back(x1[i]);
      in2.push_back(x2[i]);
    }
  }
  const int good = best.inliers;
  const Eigen::Matrix3d essential = Skew(t) * r;
  std::vector<double> errors;
  for (size_t i = 0; i < in1.size(); ++i) {
    errors.push_back(std::abs(SampsonDistance(essential, in1[i], in2[i])) * focal);
  }
  out.ok = true;
  out.rotation = r;
  out.translation = t.normalized();
  out.inliers = good;
  out.median_error_px = Median(std::move(errors));
  out.covariance = RelativePoseCovariance(in1, in2, r, t);
  return out;
}

RelativePose EstimateTranslationGivenRotation(const std::vector<Eigen::Vector2d>& pixels1,
                                              const Intrinsics& k1,
                                              const std::vector<Eigen::Vector2d>& pixels2,
                                              const Intrinsics& k2, const Eigen::Matrix3d& rotation,
                                              const RelativePoseOptions& options) {
  RelativePose out;
  out.rotation = rotation;
  out.matches = static_cast<int>(std::min(pixels1.size(), pixels2.size()));
  // Two correspondences define the direction: the essential matrix's five-point minimum does
  // not apply.
  RelativePoseOptions checked = options;
  checked.min_inliers = std::max(options.min_inliers, 5);
  std::optional<std::string> bad = checked.Check();
  if (!bad && options.min_inliers < 2) bad = "min_inliers must be >= 2";
  if (bad) {
    out.failure = "BAD_OPTIONS";
    out.message = *bad;
    return out;
  }
  if (pixels1.size() != pixels2.size() || out.matches < std::max(2, options.min_inliers)) {
    out.failure = "TOO_FEW_MATCHES";
    out.message = std::to_string(out.matches) + " matches, at least " +
                  std::to_string(std::max(2, options.min_inliers)) + " needed";
    return out;
  }
  const size_t n = pixels1.size();
  std::vector<Eigen::Vector3d> x1(n), x2(n), normal(n);
  for (size_t i = 0; i < n; ++i) {
    x1[i] = RayThroughPixel(k1, pixels1[i]);
    x2[i] = RayThroughPixel(k2, pixels2[i]);
    normal[i] = (rotation * x1[i]).cross(x2[i]);  // t . normal = 0 for the true t
  }
  const double focal = 0.25 * (k1.fx + k1.fy + k2.fx + k2.fy);
  const double threshold = options.ransac_threshold_px / focal;
  const auto inliers_of = [&](const Eigen::Vector3d& t, std::vector<bool>& mask) {
    const Eigen::Matrix3d e = Skew(t) * rotation;
    int count = 0;
    mask.assign(n, false);
    for (size_t i = 0; i < n; ++i) {
      mask[i] = std::abs(SampsonDistance(e, x1[i], x2[i])) < threshold;
      count += mask[i] ? 1 : 0;
    }
    return count;
  };
  // RANSAC over pairs, with a fixed seed: the same input gives the same answer.
  Eigen::Vector3d best_t = Eigen::Vector3d::Zero();
  std::vector<bool> mask, best_mask;
  int best = 0;
  uint64_t seed = 0x2545f4914f6cdd1dull ^ n;
  int needed = options.max_iterations;
  for (int it = 0; it < std::min(needed, options.max_iterations); ++it) {
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    const size_t a = static_cast<size_t>((seed >> 33) % n);
    const size_t b = static_cast<size_t>((seed >> 11) % n);
    if (a == b) continue;
    const Eigen::Vector3d t = normal[a].cross(normal[b]);
    if (t.norm() < 1e-12) continue;
    const int count = inliers_of(t.normalized(), mask);
    if (count > best) {
      best = count;
      best_t = t.normalized();
      best_mask = mask;
      const double w = static_cast<double>(count) / static_cast<double>(n);
      const double miss = std::max(1e-12, 1.0 - w * w);
      if (miss < 1.0) {
        needed = static_cast<int>(std::ceil(std::log(1.0 - options.confidence) / std::log(miss)));
      }
    }
  }
  if (best < options.min_inliers) {
    out.failure = "TOO_FEW_INLIERS";
    out.message = std::to_string(best) + " inliers, at least " +
                  std::to_string(options.min_inliers) + " needed";
    return out;
  }
  // Least squares on the inliers (the normals' directions, so that each counts alike), twice.
  Eigen::Vector3d t = best_t;
  mask = best_mask;
  for (int round = 0; round < 2; ++round) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < n; ++i) {
      if (!mask[i] || normal[i].norm() < 1e-12) continue;
      const Eigen::Vector3d u = normal[i].normalized();
      m += u * u.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m);
    const Eigen::Vector3d refined = eig.eigenvectors().col(0);
    if (inliers_of(refined, mask) < options.min_inliers) {
      inliers_of(t, mask);
      break;
    }
    t = refined;
  }
  // The sign: the one that puts the inliers in front of both cameras, by majority
  // (rotation * x1 * d1 + t = x2 * d2), of those with more parallax than the median (a point
  // with none has depths of either sign).
  std::vector<double> parallax(n, 0.0);  // sine of the angle between rotation * x1 and x2
  std::vector<double> inlier_parallax;
  for (size_t i = 0; i < n; ++i) {
    if (!mask[i]) continue;
    parallax[i] = normal[i].norm() / (x1[i].norm() * x2[i].norm());
    inlier_parallax.push_back(parallax[i]);
  }
  const double median_parallax = Median(std::move(inlier_parallax));
  int front = 0, behind = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!mask[i] || parallax[i] < median_parallax) continue;
    Eigen::Matrix<double, 3, 2> a;
    a << rotation * x1[i], -x2[i];
    const Eigen::Vector2d d = a.colPivHouseholderQr().solve(-t);
    if (d[0] > 0 && d[1] > 0) ++front;
    if (d[0] < 0 && d[1] < 0) ++behind;
  }
  if (behind > front) t = -t;
  out.ok = true;
  out.translation = t;
  out.inlier_mask = mask;
  out.inliers = static_cast<int>(std::count(mask.begin(), mask.end(), true));
  const Eigen::Matrix3d essential = Skew(t) * rotation;
  std::vector<double> errors;
  for (size_t i = 0; i < n; ++i) {
    if (mask[i]) errors.push_back(std::abs(SampsonDistance(essential, x1[i], x2[i])) * focal);
  }
  out.median_error_px = Median(std::move(errors));
  return out;
}

}  // namespace camnav
