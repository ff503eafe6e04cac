// camnav check BUILDING.json [--json]: validates a building file.
#include <iostream>

#include <nlohmann/json.hpp>

#include "config/building_json.h"
#include "config/building_loader.h"
#include "tools/commands.h"

namespace camnav::tools {
namespace {

std::string Plural(size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

int RunCheck(const std::string& path, bool as_json) {
  const config::LoadResult result = config::LoadBuildingFile(path);
  if (as_json) {
    nlohmann::json out = {{"ok", result.ok()}, {"file", path}};
    if (result.ok()) {
      out["building"] = result.building->id();
      out["summary"] = config::SummaryJson(config::Summarize(*result.building));
    } else {
      out["errors"] = config::ProblemsJson(result.errors);
    }
    out["warnings"] = config::ProblemsJson(result.warnings);
    std::cout << out.dump(2) << "\n";
    return result.ok() ? kOk : kBadInput;
  }
  if (result.ok()) {
    const auto s = config::Summarize(*result.building);
    std::cout << "ok: " << result.building->id() << " (" << result.building->name()
              << "): " << Plural(s.floors, "floor", "floors") << ", "
              << Plural(s.areas, "area", "areas") << ", "
              << Plural(s.landmarks, "landmark", "landmarks") << " ("
              << Plural(s.destinations, "destination", "destinations") << "), "
              << Plural(s.links, "link", "links") << ", " << Plural(s.cameras, "camera", "cameras")
              << ", " << Plural(s.pois, "POI", "POIs") << "\n";
  } else {
    std::cout << path << ": " << Plural(result.errors.size(), "problem", "problems") << "\n";
    for (const auto& p : result.errors) std::cout << "error: " << p.ToString() << "\n";
  }
  for (const auto& p : result.warnings) std::cout << "warning: " << p.ToString() << "\n";
  return result.ok() ? kOk : kBadInput;
}

}  // namespace

void AddCheckCommand(CLI::App& app, CommandContext& context) {
  auto* cmd = app.add_subcommand("check", "Validate a building file; list every problem");
  auto path = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("building", *path, "camnav.building/1 JSON file")->required();
  cmd->add_flag("--json", *as_json, "Print one JSON document");
  cmd->callback([&context, path, as_json] { context.exit_code = RunCheck(*path, *as_json); });
}

}  // namespace camnav::tools
