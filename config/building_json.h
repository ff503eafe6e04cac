// JSON views of a loaded Building for the API and tools. The public view never carries camera
// sources (they may hold credentials).
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "config/building_loader.h"
#include "core/building/building.h"

namespace camnav::config {

// Floors, areas, landmarks, links, cameras (without source) and POIs, in the file's field names.
nlohmann::json PublicBuildingJson(const Building& building);

// The intrinsics object of building-format.md.
nlohmann::json IntrinsicsJson(const Intrinsics& intrinsics);
// The same object read back (e.g. from a WebSocket hello); problems appended to `errors`, at
// JSON pointers below `path`.
std::optional<Intrinsics> IntrinsicsFromJson(const nlohmann::json& j, const std::string& path,
                                             std::vector<Problem>& errors);
// {"rotation": [9 numbers, row-major], "translation": [3 numbers]}
nlohmann::json RigidJson(const Rigid3d& transform);

nlohmann::json ProblemsJson(const std::vector<Problem>& problems);
nlohmann::json SummaryJson(const BuildingSummary& summary);

}  // namespace camnav::config
