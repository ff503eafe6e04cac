#include "core/vo/floor_step.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Dense>

#include "core/geometry/median.h"

namespace camnav {
namespace {
constexpr double kDeg = M_PI / 180.0;
}  // namespace

std::optional<std::string> FloorStepOptions::Check() const {
  if (!(min_below_horizon_deg >= 0 && min_below_horizon_deg < 90)) {
    return "min_below_horizon_deg must be in [0, 90)";
  }
  if (!(min_parallax_deg > 0 && min_parallax_deg < 90)) {
    return "min_parallax_deg must be in (0, 90)";
  }
  if (!(height_tolerance > 0 && height_tolerance < 1)) return "height_tolerance must be in (0, 1)";
  if (min_points < 3) return "min_points must be >= 3";
  if (!(min_share >= 0 && min_share <= 1)) return "min_share must be in [0, 1]";
  if (!(min_height_m > 0 && std::isfinite(min_height_m))) return "min_height_m must be > 0";
  return std::nullopt;
}

std::optional<FloorStep> StepFromFloor(const std::vector<Eigen::Vector3d>& before,
                                       const std::vector<Eigen::Vector3d>& now,
                                       const Eigen::Matrix3d& now_from_before,
                                       const Eigen::Vector3d& direction_in_now,
                                       const Eigen::Vector3d& down_in_before, double height_m,
                                       const FloorStepOptions& options) {
  if (before.size() != now.size() || !(height_m >= options.min_height_m)) return std::nullopt;
  const double min_down = std::sin(options.min_below_horizon_deg * kDeg);
  const double max_cos = std::cos(options.min_parallax_deg * kDeg);
  const Eigen::Vector3d& t = direction_in_now;
  // Heights below the first camera of the points triangulated with a step of 1 (the midpoint
  // of the closest approach of the two rays).
  std::vector<double> heights;
  for (size_t i = 0; i < before.size(); ++i) {
    const Eigen::Vector3d a = before[i].normalized();
    if (a.dot(down_in_before) < min_down) continue;
    const Eigen::Vector3d u = now_from_before * a;
    const Eigen::Vector3d v = now[i].normalized();
    const double c = u.dot(v);
    if (c > max_cos) continue;  // too little parallax
    const double det = 1.0 - c * c;
    const double depth_now = (v.dot(t) - c * u.dot(t)) / det;
    const double depth_before = -u.dot(t) + c * depth_now;
    if (depth_before <= 0 || depth_now <= 0) continue;
    const Eigen::Vector3d x_before =
        0.5 * (depth_before * a + now_from_before.transpose() * (depth_now * v - t));
    const double h = x_before.dot(down_in_before);
    if (h > 0) heights.push_back(h);
  }
  FloorStep out;
  out.candidates = static_cast<int>(heights.size());
  if (out.candidates < options.min_points) return std::nullopt;
  const std::vector<size_t> group = FloorGroup(heights, options.height_tolerance);
  out.floor_points = static_cast<int>(group.size());
  if (out.floor_points < options.min_points ||
      out.floor_points < options.min_share * out.candidates) {
    return std::nullopt;
  }
  std::vector<double> floor_heights;
  for (size_t i : group) floor_heights.push_back(heights[i]);
  out.step_m = height_m / Median(std::move(floor_heights));
  return out;
}

std::vector<size_t> FloorGroup(const std::vector<double>& heights_m, double tolerance) {
  // In logarithms, so that the tolerance is a share at every height.
  std::vector<std::pair<double, size_t>> log_heights;
  for (size_t i = 0; i < heights_m.size(); ++i) {
    if (heights_m[i] > 0) log_heights.emplace_back(std::log(heights_m[i]), i);
  }
  std::sort(log_heights.begin(), log_heights.end());
  const double width = 2.0 * std::log1p(tolerance);
  size_t best_begin = 0, best_end = 0;
  for (size_t i = 0, j = 0; i < log_heights.size(); ++i) {
    while (j < log_heights.size() && log_heights[j].first - log_heights[i].first <= width) ++j;
    if (j - i >= best_end - best_begin) {
      best_begin = i;
      best_end = j;
    }
  }
  std::vector<size_t> group;
  for (size_t i = best_begin; i < best_end; ++i) group.push_back(log_heights[i].second);
  return group;
}

}  // namespace camnav
