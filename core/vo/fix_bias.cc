#include "core/vo/fix_bias.h"

#include <cmath>

namespace camnav {

std::optional<std::string> FixBiasOptions::Check() const {
  if (!(window_s >= 0 && std::isfinite(window_s))) return "window_s must be >= 0";
  if (min_fixes < 2) return "min_fixes must be >= 2";
  if (!(chi2 > 0 && std::isfinite(chi2))) return "chi2 must be > 0";
  return std::nullopt;
}

std::optional<Eigen::Vector2d> FixBias::Add(double t_s, const Eigen::Vector2d& innovation_m,
                                            double variance_m2) {
  if (!(o_.window_s > 0) || !innovation_m.allFinite() || !(variance_m2 > 0) ||
      !std::isfinite(variance_m2)) {
    return std::nullopt;
  }
  // (A clock that went back starts the window again.)
  if (!window_.empty() && t_s < window_.back().t_s) window_.clear();
  window_.push_back({t_s, innovation_m, variance_m2});
  while (t_s - window_.front().t_s > o_.window_s) window_.pop_front();
  if (static_cast<int>(window_.size()) < o_.min_fixes) return std::nullopt;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double variance = 0.0;
  for (const Innovation& i : window_) {
    sum += i.d_m;
    variance += i.variance_m2;
  }
  if (sum.squaredNorm() / variance <= o_.chi2) return std::nullopt;
  return Eigen::Vector2d(sum / static_cast<double>(window_.size()));
}

}  // namespace camnav
