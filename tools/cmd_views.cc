// camnav views --building B.json [--out B2.json]: computes each POI's region in each camera's
// image from the camera's pose and the POI's plane, where the POI faces the camera, lies fully
// inside its image and no wall is in between. Prints them, or writes a building file with the
// `views` replaced. For drafting a building file; check real cameras' views on their images.
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "config/building_loader.h"
#include "tools/commands.h"

namespace camnav::tools {
namespace {

using nlohmann::json;

int RunViews(const std::string& path, const std::string& out_path) {
  config::LoadOptions options;
  options.check_files = false;
  const auto loaded = config::LoadBuildingFile(path, options);
  if (!loaded.ok()) {
    std::cerr << path << ": not a valid building file (run camnav check)\n";
    return kBadInput;
  }
  const Building& b = *loaded.building;
  std::ifstream in(path);
  json doc = json::parse(in);
  for (size_t p = 0; p < b.pois().size(); ++p) {
    const Poi& poi = b.pois()[p];
    json views = json::object();
    if (!poi.plane) {
      std::cerr << "poi " << poi.id << ": no plane, views left as they are\n";
      continue;
    }
    const auto corners = poi.plane->Corners(poi.position_in_floor);
    for (const Camera& cam : b.cameras()) {
      if (cam.floor != poi.floor || !cam.cam_from_floor) continue;
      const Eigen::Vector3d to_cam = cam.position_in_floor - poi.position_in_floor;
      if (poi.plane->normal_in_floor.dot(to_cam) <= 0) continue;  // seen from behind
      if (b.WallBetween(poi.floor, cam.position_in_floor.head<2>(),
                        poi.position_in_floor.head<2>())) {
        continue;
      }
      json polygon = json::array();
      bool inside = true;
      for (const auto& c : corners) {
        const auto px = ProjectToPixel(cam.intrinsics, *cam.cam_from_floor * c);
        if (!px || !cam.intrinsics.Contains(*px)) {
          inside = false;
          break;
        }
        polygon.push_back({std::round(px->x()), std::round(px->y())});
      }
      if (!inside) continue;
      views[cam.id] = polygon;
      std::cout << poi.id << " in " << cam.id << ": " << polygon.dump() << "\n";
    }
    if (views.empty()) std::cout << poi.id << ": seen by no camera\n";
    doc["pois"][p]["views"] = views;
  }
  if (!out_path.empty()) {
    std::ofstream out(out_path);
    out << doc.dump(1) << "\n";
    if (!out) {
      std::cerr << "--out: cannot write " << out_path << "\n";
      return kBadInput;
    }
    std::cout << "wrote " << out_path << "\n";
  }
  return kOk;
}

}  // namespace

void AddViewsCommand(CLI::App& app, CommandContext& context) {
  auto* cmd = app.add_subcommand(
      "views", "Compute POI regions in camera images from camera poses and POI planes");
  auto building = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("--building", *building, "Building file")->required();
  cmd->add_option("--out", *out, "Write the building with these views here");
  cmd->callback([&context, building, out] { context.exit_code = RunViews(*building, *out); });
}

}  // namespace camnav::tools
