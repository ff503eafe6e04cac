// The immutable description of one building (format camnav.building/1, see
// docs/building-format.md): floors, walls, areas, the landmark graph, fixed cameras and POIs.
// config/ validates a file and builds this; everything else only reads it.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/camera.h"
#include "core/geometry/polygon.h"
#include "core/geometry/rigid3.h"

namespace camnav {

// Raster floor plan: the pixel of floor point (x, y) is origin_px + px_per_m * (x, -y).
struct FloorImage {
  std::string path;  // absolute, or relative to the building file's folder
  double px_per_m = 0.0;
  Eigen::Vector2d origin_px = Eigen::Vector2d::Zero();

  Eigen::Vector2d PixelFromFloor(const Eigen::Vector2d& point_in_floor) const;
  Eigen::Vector2d FloorFromPixel(const Eigen::Vector2d& pixel) const;
};

struct Floor {
  std::string id;
  std::string name;
  double elevation_m = 0.0;
  double height_m = 3.0;
  std::optional<FloorImage> image;
};

struct Wall {
  size_t floor = 0;
  std::vector<Eigen::Vector2d> polyline;
  double height_m = 3.0;
};

struct Area {
  std::string id;
  std::string name;
  std::string category;
  size_t floor = 0;
  Polygon2d polygon;  // simple, no repeated closing point
};

struct Landmark {
  std::string id;
  std::string name;  // empty when the landmark is not a named destination
  std::string kind;
  size_t floor = 0;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  std::optional<size_t> area;
};

struct Link {
  size_t from = 0;
  size_t to = 0;
  double length_m = 0.0;
  bool accessible = true;
  bool oneway = false;  // walkable only from -> to
  std::string kind;
};

struct Camera {
  std::string id;
  std::string name;
  size_t floor = 0;
  // The source with {ENV} credentials resolved: never log or serve it; use source_redacted.
  std::string source;
  std::string source_redacted;
  double fps = 2.0;
  Intrinsics intrinsics;
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();
  // Known when the file gives `rotation` or `cam_from_floor`.
  std::optional<Rigid3d> cam_from_floor;
};

// A POI as a planar rectangle centred on its position.
struct PoiPlane {
  Eigen::Vector3d normal_in_floor = Eigen::Vector3d::UnitX();  // out of the wall, unit
  Eigen::Vector3d up_in_floor = Eigen::Vector3d::UnitZ();      // unit, orthogonal to normal
  double width_m = 0.0;
  double height_m = 0.0;

  // Corners in the floor frame, in the order top-left, top-right, bottom-right, bottom-left as
  // seen from in front of the POI.
  std::vector<Eigen::Vector3d> Corners(const Eigen::Vector3d& center_in_floor) const;
};

struct PoiView {
  size_t camera = 0;
  Polygon2d region_px;  // the POI's region in that camera's image
};

struct Poi {
  std::string id;
  std::string name;
  size_t floor = 0;
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();  // iSAT's C
  std::optional<PoiPlane> plane;
  std::optional<size_t> landmark;
  std::vector<PoiView> views;
};

// Everything a file says, with references already resolved to indices.
struct BuildingData {
  std::string id;
  std::string name;
  std::vector<Floor> floors;
  std::vector<Wall> walls;
  std::vector<Area> areas;
  std::vector<Landmark> landmarks;
  std::vector<Link> links;
  std::vector<Camera> cameras;
  std::vector<Poi> pois;
};

class Building {
 public:
  // `data` must be consistent (indices in range); config/'s loader guarantees it.
  explicit Building(BuildingData data);

  const std::string& id() const { return data_.id; }
  const std::string& name() const { return data_.name; }
  const std::vector<Floor>& floors() const { return data_.floors; }
  const std::vector<Wall>& walls() const { return data_.walls; }
  const std::vector<Area>& areas() const { return data_.areas; }
  const std::vector<Landmark>& landmarks() const { return data_.landmarks; }
  const std::vector<Link>& links() const { return data_.links; }
  const std::vector<Camera>& cameras() const { return data_.cameras; }
  const std::vector<Poi>& pois() const { return data_.pois; }

  std::optional<size_t> FindFloor(std::string_view id) const;
  std::optional<size_t> FindArea(std::string_view id) const;
  std::optional<size_t> FindLandmark(std::string_view id) const;
  std::optional<size_t> FindCamera(std::string_view id) const;
  std::optional<size_t> FindPoi(std::string_view id) const;

  // The area on `floor` containing `point`, the first listed one when areas overlap.
  std::optional<size_t> AreaAt(size_t floor, const Eigen::Vector2d& point) const;

  // The bounding box (lowest, highest corner) of a floor's walls, areas and landmarks; empty
  // when the floor has none.
  std::optional<std::pair<Eigen::Vector2d, Eigen::Vector2d>> FloorBounds(size_t floor) const;

  // True when a wall of `floor` crosses the straight line between two floor points
  // (line of sight: walls reach the ceiling).
  bool WallBetween(size_t floor, const Eigen::Vector2d& from, const Eigen::Vector2d& to) const;

 private:
  using Index = std::unordered_map<std::string, size_t>;
  template <typename T>
  static Index MakeIndex(const std::vector<T>& items);
  static std::optional<size_t> Lookup(const Index& index, std::string_view id);

  BuildingData data_;
  Index floor_index_;
  Index area_index_;
  Index landmark_index_;
  Index camera_index_;
  Index poi_index_;
};

}  // namespace camnav
