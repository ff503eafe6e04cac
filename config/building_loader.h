// Loads a camnav.building/1 file (docs/building-format.md) into an immutable core Building.
// Every problem is reported with its JSON pointer; a file with errors yields no Building.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/problem.h"
#include "core/building/building.h"

namespace camnav::config {

struct LoadOptions {
  // Folder that relative `file:` sources and floor image paths are relative to.
  std::string base_dir = ".";
  // Looks up {ENV_NAME} placeholders in camera sources; the process environment by default.
  std::function<std::optional<std::string>(const std::string&)> getenv;
  // Warn when a floor image or a `file:` source does not exist.
  bool check_files = true;
  // Files larger than this are refused before parsing.
  size_t max_bytes = size_t{16} << 20;
  // Deeper nesting of arrays and objects is refused before parsing.
  int max_depth = 32;

  std::optional<std::string> Check() const;
};

struct BuildingSummary {
  size_t floors = 0, walls = 0, areas = 0, landmarks = 0, links = 0, cameras = 0, pois = 0,
         destinations = 0;
};

struct LoadResult {
  std::shared_ptr<const Building> building;  // null when `errors` is not empty
  std::vector<Problem> errors;
  std::vector<Problem> warnings;

  bool ok() const { return building != nullptr; }
};

// Parses and checks `text` as a building file.
LoadResult LoadBuildingText(std::string_view text, const LoadOptions& options = {});

// Reads `path` and loads it with base_dir set to the file's folder (options.base_dir ignored).
LoadResult LoadBuildingFile(const std::string& path, LoadOptions options = {});

BuildingSummary Summarize(const Building& building);

// Reads an intrinsics file (the intrinsics object of the building format); empty with
// `errors` filled when it is not valid.
std::optional<Intrinsics> LoadIntrinsicsFile(const std::string& path, std::vector<Problem>& errors);

}  // namespace camnav::config
