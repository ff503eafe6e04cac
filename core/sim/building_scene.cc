#include "core/sim/building_scene.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace camnav::sim {

std::vector<PointLight> CeilingLights(const Building& b, size_t floor, double spacing_m) {
  std::vector<PointLight> lights;
  const auto box = b.FloorBounds(floor);
  if (!box || !(spacing_m > 0)) return lights;
  const auto& [lo, hi] = *box;
  const double z = b.floors()[floor].height_m - 0.05;
  for (double x = lo.x() + 0.5 * spacing_m; x < hi.x(); x += spacing_m) {
    for (double y = lo.y() + 0.5 * spacing_m; y < hi.y(); y += spacing_m) {
      lights.push_back({Eigen::Vector3d(x, y, z), 0.35, 3.0});
    }
  }
  return lights;
}

BuiltScene BuildScene(const Building& b, size_t floor, const SceneStyle& style) {
  BuiltScene out;
  Scene& scene = out.scene;
  const double height = b.floors()[floor].height_m;
  for (const Wall& w : b.walls()) {
    if (w.floor != floor || !style.wall) continue;
    for (size_t i = 0; i + 1 < w.polyline.size(); ++i) {
      const Eigen::Vector2d& p = w.polyline[i];
      const Eigen::Vector2d& q = w.polyline[i + 1];
      if ((q - p).norm() < 1e-6) continue;
      Surface s;
      s.origin = Eigen::Vector3d(p.x(), p.y(), w.height_m);
      s.u_edge = Eigen::Vector3d(q.x() - p.x(), q.y() - p.y(), 0.0);
      s.v_edge = Eigen::Vector3d(0.0, 0.0, -w.height_m);
      s.texture = style.wall;
      s.tile_u_m = style.wall_tile_m;
      s.tile_v_m = style.wall_tile_m;
      s.name = "wall";
      scene.surfaces.push_back(s);
    }
  }
  if (const auto box = b.FloorBounds(floor)) {
    const auto& [lo, hi] = *box;
    const Eigen::Vector2d size = hi - lo;
    if (style.floor) {
      Surface s;
      s.origin = Eigen::Vector3d(lo.x(), hi.y(), 0.0);
      s.u_edge = Eigen::Vector3d(size.x(), 0.0, 0.0);
      s.v_edge = Eigen::Vector3d(0.0, -size.y(), 0.0);
      s.texture = style.floor;
      s.tile_u_m = s.tile_v_m = style.floor_tile_m;
      s.name = "floor";
      scene.surfaces.push_back(s);
    }
    if (style.ceiling) {
      Surface s;
      s.origin = Eigen::Vector3d(lo.x(), lo.y(), height);
      s.u_edge = Eigen::Vector3d(size.x(), 0.0, 0.0);
      s.v_edge = Eigen::Vector3d(0.0, size.y(), 0.0);
      s.texture = style.ceiling;
      s.tile_u_m = s.tile_v_m = style.ceiling_tile_m;
      s.name = "ceiling";
      scene.surfaces.push_back(s);
    }
  }
  for (const Poi& poi : b.pois()) {
    if (poi.floor != floor) continue;
    if (!poi.plane) {
      out.problems.push_back("POI \"" + poi.id + "\" has no plane: left out of the scene");
      continue;
    }
    const auto it = style.poi_textures.find(poi.id);
    auto texture = it != style.poi_textures.end() ? it->second : style.default_poi;
    if (!texture) {
      out.problems.push_back("POI \"" + poi.id + "\" has no texture: left out of the scene");
      continue;
    }
    // 5 mm in front of the wall so that the wall never shows through.
    Surface s = FacingRectangle(poi.position_in_floor + 0.005 * poi.plane->normal_in_floor,
                                poi.plane->normal_in_floor, poi.plane->up_in_floor,
                                poi.plane->width_m, poi.plane->height_m);
    s.texture = std::move(texture);
    s.name = "poi:" + poi.id;
    scene.surfaces.push_back(s);
  }
  for (const Poster& p : style.posters) {
    if (!p.texture) continue;
    Surface s = FacingRectangle(p.center_in_floor + 0.005 * p.normal_in_floor, p.normal_in_floor,
                                Eigen::Vector3d::UnitZ(), p.width_m, p.height_m);
    s.texture = p.texture;
    s.name = "poster:" + p.name;
    scene.surfaces.push_back(s);
  }
  scene.lighting = style.lighting;
  if (scene.lighting.lights.empty()) {
    scene.lighting.lights = CeilingLights(b, floor, style.light_spacing_m);
  }
  return out;
}

}  // namespace camnav::sim
