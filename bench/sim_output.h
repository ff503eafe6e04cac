// What the benchmarks share: a camnav sim output folder read back (its building, the phone's
// intrinsics, the manifest) and percentiles.
#pragma once

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/building_loader.h"

namespace camnav::bench {

struct SimOutput {
  std::shared_ptr<const Building> building;
  Intrinsics phone;
  nlohmann::json manifest;
};

// DIR/building.json, DIR/phone/intrinsics.json and DIR/manifest.json; none (with the problem on
// stderr) when one is missing or invalid.
inline std::optional<SimOutput> LoadSimOutput(const std::filesystem::path& dir) {
  const auto loaded = config::LoadBuildingFile((dir / "building.json").string());
  if (!loaded.ok()) {
    std::cerr << dir.string() << "/building.json: not a valid building (render it first)\n";
    return std::nullopt;
  }
  std::vector<config::Problem> problems;
  const auto k = config::LoadIntrinsicsFile((dir / "phone/intrinsics.json").string(), problems);
  std::ifstream mf(dir / "manifest.json");
  auto manifest = nlohmann::json::parse(mf, nullptr, false);
  if (!k || manifest.is_discarded()) {
    std::cerr << dir.string() << ": no phone intrinsics or manifest\n";
    return std::nullopt;
  }
  return SimOutput{loaded.building, *k, std::move(manifest)};
}

inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(p * static_cast<double>(v.size() - 1) + 0.5)];
}

}  // namespace camnav::bench
