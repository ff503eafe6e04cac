#include "core/vo/heading_reference.h"

#include <cmath>

#include <Eigen/Dense>

namespace camnav {
namespace {

constexpr double kRadPerDeg = M_PI / 180.0;

double WrapRad(double a) { return std::remainder(a, 2.0 * M_PI); }

}  // namespace

std::optional<std::string> HeadingReferenceOptions::Check() const {
  if (!(window_s >= 0 && std::isfinite(window_s))) return "window_s must be >= 0";
  if (!(fix_sigma_deg > 0 && std::isfinite(fix_sigma_deg))) return "fix_sigma_deg must be > 0";
  if (!(rate_sigma_deg_s > 0 && std::isfinite(rate_sigma_deg_s))) {
    return "rate_sigma_deg_s must be > 0";
  }
  if (!(outlier_deg > 0)) return "outlier_deg must be > 0";
  return std::nullopt;
}

double YawRad(const Eigen::Matrix3d& rotation) {
  return std::atan2(rotation(1, 0), rotation(0, 0));
}

Eigen::Matrix3d HeadingPrediction::FloorFromCam(const Eigen::Quaterniond& ref_from_cam) const {
  return Eigen::AngleAxisd(floor_from_ref_yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
         ref_from_cam.toRotationMatrix();
}

Eigen::Matrix3d FloorFromRef(const Eigen::Matrix3d& cam_from_floor_rotation,
                             const Eigen::Quaterniond& ref_from_cam) {
  return cam_from_floor_rotation.transpose() * ref_from_cam.toRotationMatrix().transpose();
}

void HeadingReference::Add(double t_s, const Eigen::Matrix3d& floor_from_ref) {
  if (!(o_.window_s > 0) || !std::isfinite(t_s) || !floor_from_ref.allFinite()) return;
  const double yaw = YawRad(floor_from_ref);
  // (A clock that went back starts the fit again.)
  if (!fixes_.empty() && t_s < fixes_.back().t_s) fixes_.clear();
  fixes_.push_back({t_s, yaw});
  while (t_s - fixes_.front().t_s > o_.window_s) fixes_.pop_front();
  Refit();
}

void HeadingReference::Refit() {
  fit_.reset();
  if (fixes_.empty()) return;
  const Sample& newest = fixes_.back();
  const double w = 1.0 / std::pow(o_.fix_sigma_deg * kRadPerDeg, 2);
  const double rate_info = 1.0 / std::pow(o_.rate_sigma_deg_s * kRadPerDeg, 2);
  const double outlier = o_.outlier_deg * kRadPerDeg;
  std::vector<bool> in(fixes_.size(), true);
  for (int pass = 0; pass < 4; ++pass) {
    // Weighted least squares of offset = a + rate x (t - newest), the rate's prior at zero.
    Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    size_t used = 0;
    for (size_t i = 0; i < fixes_.size(); ++i) {
      if (!in[i]) continue;
      const double dt = fixes_[i].t_s - newest.t_s;
      const double y = WrapRad(fixes_[i].yaw_rad - newest.yaw_rad);
      const Eigen::Vector2d j(1.0, dt);
      info += w * j * j.transpose();
      rhs += w * j * y;
      ++used;
    }
    if (used == 0) {  // the fixes disagree with each other: no reference
      fit_.reset();
      return;
    }
    info(1, 1) += rate_info;
    const Eigen::Matrix2d covariance = info.inverse();
    const Eigen::Vector2d x = covariance * rhs;
    fit_ = Fit{newest.t_s, WrapRad(newest.yaw_rad + x(0)), x(1), covariance, used};
    bool changed = false;
    for (size_t i = 0; i < fixes_.size(); ++i) {
      const double dt = fixes_[i].t_s - newest.t_s;
      const double residual = WrapRad(fixes_[i].yaw_rad - newest.yaw_rad) - x(0) - x(1) * dt;
      const bool inlier = std::abs(residual) <= outlier;
      changed = changed || inlier != in[i];
      in[i] = inlier;
    }
    if (!changed) return;
  }
}

std::optional<HeadingPrediction> HeadingReference::Predict(double t_s) const {
  if (!fit_ || !std::isfinite(t_s)) return std::nullopt;
  const double dt = t_s - fit_->t0_s;
  const Eigen::Vector2d j(1.0, dt);
  HeadingPrediction p;
  p.floor_from_ref_yaw_rad = WrapRad(fit_->yaw0_rad + fit_->rate_rad_s * dt);
  p.sigma_rad = std::sqrt(std::max(0.0, j.dot(fit_->covariance * j)));
  return p;
}

void HeadingReference::Clear() {
  fixes_.clear();
  fit_.reset();
}

}  // namespace camnav
