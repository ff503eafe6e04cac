// The rendered walks the web client's "Try the demo walk" plays through the WebSocket in place
// of a camera: the phone sequences of a `camnav sim` output folder (its manifest.json), their
// frames, intrinsics and sensor readings (gravity, attitude, steps). Never the ground truth beside
// them.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/geometry/camera.h"

namespace camnav::server {

struct DemoWalk {
  std::string id;
  std::string to;  // the destination the walk was rendered for
  double fps = 10;
  int count = 0;                                // frames 0 .. count-1
  std::string frame_pattern;                    // absolute, one %0Nd
  Intrinsics intrinsics;                        // the rendered phone's
  std::vector<std::array<double, 3>> gravity;   // per frame (empty: no sensors file)
  std::vector<std::array<double, 4>> attitude;  // per frame, [w, x, y, z] (empty: none sent)
  std::vector<double> steps;                    // per frame, the pedometer's (empty: none sent)
};

struct DemoWalks {
  std::string building_id;  // the building the walks were rendered in
  std::vector<DemoWalk> walks;

  const DemoWalk* Find(std::string_view id) const;
  // The file of frame `index` of `walk`, or empty when out of range.
  std::string FramePath(const DemoWalk& walk, int index) const;
};

// Reads DIR/manifest.json (camnav.sim/1) and the walks' intrinsics and sensors files; the
// problem, naming the file, when something is missing or malformed. Limits: 64 walks, 100,000
// frames each.
std::variant<DemoWalks, std::string> LoadDemoWalks(const std::string& dir);

// {"building", "walks": [{"id", "to", "fps", "frames", "intrinsics", "gravity", "attitude",
// "steps"}]}
nlohmann::json DemoWalksJson(const DemoWalks& demo);

}  // namespace camnav::server
