// Helpers shared by the config tests: paths of the fixtures and a fixed environment.
#pragma once

#include <optional>
#include <string>

#include "config/building_loader.h"

namespace camnav::testing {

inline std::string SourcePath(const std::string& relative) {
  return std::string(CAMNAV_SOURCE_DIR) + "/" + relative;
}

// Loader options whose {ENV} lookups see only CAM_USER and CAM_PASS.
inline config::LoadOptions FixedEnvOptions() {
  config::LoadOptions options;
  options.getenv = [](const std::string& name) -> std::optional<std::string> {
    if (name == "CAM_USER") return "viewer";
    if (name == "CAM_PASS") return "s3cret";
    return std::nullopt;
  };
  return options;
}

}  // namespace camnav::testing
