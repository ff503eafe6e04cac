#include "core/semantic/semantic_map.h"

#include <cmath>

namespace camnav {

std::optional<std::string> SemanticMapOptions::Check() const {
  if (!(view_side_m >= 0.0) || view_side_m > 1.0) return "view_side_m must be in [0, 1]";
  if (max_points < 1) return "max_points must be >= 1";
  if (!(max_range_m > 0.0)) return "max_range_m must be > 0";
  if (!(max_depth_sigma_m > 0.0)) return "max_depth_sigma_m must be > 0";
  if (!(max_seen_from_sigma_m > 0.0)) return "max_seen_from_sigma_m must be > 0";
  if (!(max_seen_from_shift_m > 0.0)) return "max_seen_from_shift_m must be > 0";
  return std::nullopt;
}

namespace {

// The fraction along a -> b where it first crosses a wall of `floor` (1 when it crosses none).
double FirstWallCrossing(const Building& building, size_t floor, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  double first = 1.0;
  for (const Wall& w : building.walls()) {
    if (w.floor != floor) continue;
    for (size_t i = 0; i + 1 < w.polyline.size(); ++i) {
      const Eigen::Vector2d p = w.polyline[i];
      const Eigen::Vector2d e = w.polyline[i + 1] - p;
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;  // parallel
      const Eigen::Vector2d ap = p - a;
      const double t = (ap.x() * e.y() - ap.y() * e.x()) / den;  // along a -> b
      const double u = (ap.x() * d.y() - ap.y() * d.x()) / den;  // along the wall
      if (t > 0.0 && t < first && u >= 0.0 && u <= 1.0) first = t;
    }
  }
  return first;
}

}  // namespace

std::optional<size_t> LabelPoint(const Building& building, size_t floor,
                                 const Eigen::Vector3d& point_in_floor,
                                 const Eigen::Vector3d& seen_from_in_floor, double view_side_m) {
  const Eigen::Vector2d from = seen_from_in_floor.head<2>();
  Eigen::Vector2d at = point_in_floor.head<2>();
  const double n = (at - from).norm();
  if (n > 1e-9) {
    // A camera does not see through walls: a point placed behind the first wall on its line of
    // sight (by the errors of its triangulation) is on that wall, on the camera's side.
    const double crossing = FirstWallCrossing(building, floor, from, at);
    if (crossing < 1.0) at = from + (at - from) * crossing;
    // On (or next to) a wall: the side it was seen from.
    const double back = std::min(view_side_m, (at - from).norm());
    if (auto area = building.AreaAt(floor, at + (from - at).normalized() * back)) return area;
  }
  return building.AreaAt(floor, at);
}

SemanticMap::SemanticMap(const Building& building, SemanticMapOptions options)
    : building_(&building), options_(options) {}

bool SemanticMap::Upsert(int64_t id, SemanticPoint point) {
  auto it = points_.find(id);
  if ((point.position_in_floor - point.seen_from_in_floor).norm() > options_.max_range_m ||
      !(point.depth_sigma_m <= options_.max_depth_sigma_m) ||
      !(point.seen_from_sigma_m <= options_.max_seen_from_sigma_m) ||
      !(point.seen_from_shift_m <= options_.max_seen_from_shift_m)) {
    if (it != points_.end()) points_.erase(it);
    return false;
  }
  if (it == points_.end() && points_.size() >= options_.max_points) {
    ++refused_;
    return false;
  }
  point.area = LabelPoint(*building_, point.floor, point.position_in_floor,
                          point.seen_from_in_floor, options_.view_side_m);
  if (it == points_.end()) {
    points_.emplace(id, point);
  } else {
    it->second = point;
  }
  return true;
}

std::vector<AreaCount> SemanticMap::Counts(size_t floor) const {
  std::map<size_t, size_t> per_area;
  size_t unlabelled = 0;
  for (const auto& [id, p] : points_) {
    if (p.floor != floor) continue;
    if (p.area) {
      ++per_area[*p.area];
    } else {
      ++unlabelled;
    }
  }
  std::vector<AreaCount> out;
  for (const auto& [area, n] : per_area) out.push_back({area, n});
  if (unlabelled > 0) out.push_back({std::nullopt, unlabelled});
  return out;
}

}  // namespace camnav
