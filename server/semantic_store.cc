#include "server/semantic_store.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "config/nav_json.h"

namespace camnav::server {

SemanticStore::SemanticStore(std::shared_ptr<const Building> building, double voxel_m,
                             size_t max_points)
    : building_(std::move(building)), voxel_m_(voxel_m), map_(*building_, [&] {
        SemanticMapOptions o;
        o.max_points = max_points;
        return o;
      }()) {}

bool SemanticStore::Add(const SemanticPoint& p) {
  // The voxel's key: floor and three 16-bit cell indices (+-1.6 km at 5 cm).
  const auto cell = [&](double v) {
    return static_cast<int64_t>(std::floor(v / voxel_m_)) & int64_t{0xffff};
  };
  const int64_t key = (static_cast<int64_t>(p.floor & 0x7fff) << 48) |
                      (cell(p.position_in_floor.x()) << 32) |
                      (cell(p.position_in_floor.y()) << 16) | cell(p.position_in_floor.z());
  const bool is_new = map_.points().count(key) == 0;
  return map_.Upsert(key, p) && is_new;
}

std::vector<StoredPoint> SemanticStore::Merge(const SemanticMap& session) {
  std::vector<StoredPoint> added;
  const std::lock_guard lock(mutex_);
  for (const auto& [id, p] : session.points()) {
    if (!Add(p)) continue;
    const Eigen::Vector3d& x = p.position_in_floor;
    const Eigen::Vector3d& c = p.seen_from_in_floor;
    added.push_back(
        {building_->floors()[p.floor].id, {x.x(), x.y(), x.z()}, {c.x(), c.y(), c.z()}});
  }
  return added;
}

void SemanticStore::Load(const std::vector<StoredPoint>& points) {
  const std::lock_guard lock(mutex_);
  for (const StoredPoint& s : points) {
    const auto floor = building_->FindFloor(s.floor);
    if (!floor) continue;  // not in this version
    SemanticPoint p;
    p.floor = *floor;
    p.position_in_floor = {s.position[0], s.position[1], s.position[2]};
    p.seen_from_in_floor = {s.seen_from[0], s.seen_from[1], s.seen_from[2]};
    Add(p);
  }
}

nlohmann::json SemanticStore::Json(std::optional<size_t> floor, std::optional<size_t> area,
                                   size_t max_points) const {
  const std::lock_guard lock(mutex_);
  return config::SemanticMapJson(*building_, map_, floor, area, max_points);
}

size_t SemanticStore::size() const {
  const std::lock_guard lock(mutex_);
  return map_.points().size();
}

}  // namespace camnav::server
