#include "core/building/building.h"

#include <algorithm>

#include <Eigen/Geometry>

namespace camnav {

Eigen::Vector2d FloorImage::PixelFromFloor(const Eigen::Vector2d& point_in_floor) const {
  return origin_px + px_per_m * Eigen::Vector2d(point_in_floor.x(), -point_in_floor.y());
}

Eigen::Vector2d FloorImage::FloorFromPixel(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d d = (pixel - origin_px) / px_per_m;
  return {d.x(), -d.y()};
}

std::vector<Eigen::Vector3d> PoiPlane::Corners(const Eigen::Vector3d& center_in_floor) const {
  // Facing the POI (looking along -normal), "right" is up x normal.
  const Eigen::Vector3d right = up_in_floor.cross(normal_in_floor).normalized();
  const Eigen::Vector3d half_w = 0.5 * width_m * right;
  const Eigen::Vector3d half_h = 0.5 * height_m * up_in_floor;
  return {center_in_floor - half_w + half_h, center_in_floor + half_w + half_h,
          center_in_floor + half_w - half_h, center_in_floor - half_w - half_h};
}

template <typename T>
Building::Index Building::MakeIndex(const std::vector<T>& items) {
  Index index;
  index.reserve(items.size());
  for (size_t i = 0; i < items.size(); ++i) index.emplace(items[i].id, i);
  return index;
}

Building::Building(BuildingData data)
    : data_(std::move(data)),
      floor_index_(MakeIndex(data_.floors)),
      area_index_(MakeIndex(data_.areas)),
      landmark_index_(MakeIndex(data_.landmarks)),
      camera_index_(MakeIndex(data_.cameras)),
      poi_index_(MakeIndex(data_.pois)) {}

std::optional<size_t> Building::Lookup(const Index& index, std::string_view id) {
  const auto it = index.find(std::string(id));
  if (it == index.end()) return std::nullopt;
  return it->second;
}

std::optional<size_t> Building::FindFloor(std::string_view id) const {
  return Lookup(floor_index_, id);
}
std::optional<size_t> Building::FindArea(std::string_view id) const {
  return Lookup(area_index_, id);
}
std::optional<size_t> Building::FindLandmark(std::string_view id) const {
  return Lookup(landmark_index_, id);
}
std::optional<size_t> Building::FindCamera(std::string_view id) const {
  return Lookup(camera_index_, id);
}
std::optional<size_t> Building::FindPoi(std::string_view id) const {
  return Lookup(poi_index_, id);
}

std::optional<size_t> Building::AreaAt(size_t floor, const Eigen::Vector2d& point) const {
  for (size_t i = 0; i < data_.areas.size(); ++i) {
    const Area& area = data_.areas[i];
    if (area.floor == floor && PolygonContains(area.polygon, point)) return i;
  }
  return std::nullopt;
}

std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> Building::FloorBounds(
    size_t floor) const {
  std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> box;
  auto add = [&box](const Eigen::Vector2d& p) {
    if (!box) {
      box.emplace(p, p);
    } else {
      box->first = box->first.cwiseMin(p);
      box->second = box->second.cwiseMax(p);
    }
  };
  for (const Wall& w : data_.walls) {
    if (w.floor == floor) std::for_each(w.polyline.begin(), w.polyline.end(), add);
  }
  for (const Area& a : data_.areas) {
    if (a.floor == floor) std::for_each(a.polygon.begin(), a.polygon.end(), add);
  }
  for (const Landmark& l : data_.landmarks) {
    if (l.floor == floor) add(l.position);
  }
  return box;
}

bool Building::WallBetween(size_t floor, const Eigen::Vector2d& from,
                           const Eigen::Vector2d& to) const {
  for (const Wall& w : data_.walls) {
    if (w.floor != floor) continue;
    for (size_t i = 0; i + 1 < w.polyline.size(); ++i) {
      if (SegmentsCross(from, to, w.polyline[i], w.polyline[i + 1])) return true;
    }
  }
  return false;
}

}  // namespace camnav
