// Turns one floor of a Building into a Scene: walls extruded to their height, floor and
// ceiling, POIs and decorative posters as textured rectangles, ceiling lights.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/building/building.h"
#include "core/sim/scene.h"

namespace camnav::sim {

struct Poster {
  Eigen::Vector3d center_in_floor = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_in_floor = Eigen::Vector3d::UnitX();
  double width_m = 1.0;
  double height_m = 1.0;
  std::shared_ptr<const Texture> texture;
  std::string name;
};

struct SceneStyle {
  std::shared_ptr<const Texture> wall;
  std::shared_ptr<const Texture> floor;
  std::shared_ptr<const Texture> ceiling;
  double wall_tile_m = 2.5;
  double floor_tile_m = 1.2;
  double ceiling_tile_m = 1.2;
  // Texture of each POI, by POI id; POIs not listed use `default_poi`.
  std::map<std::string, std::shared_ptr<const Texture>> poi_textures;
  std::shared_ptr<const Texture> default_poi;
  std::vector<Poster> posters;
  Lighting lighting;  // when it has no lights, one is placed every light_spacing_m
  double light_spacing_m = 4.0;
};

struct BuiltScene {
  Scene scene;
  std::vector<std::string> problems;  // e.g. a POI without a plane (left out)
};

BuiltScene BuildScene(const Building& building, size_t floor, const SceneStyle& style);

// Places ceiling lights on a grid over the floor's areas (or walls' extent).
std::vector<PointLight> CeilingLights(const Building& building, size_t floor, double spacing_m);

}  // namespace camnav::sim
