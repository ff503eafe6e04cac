// camnav route --building B --from A --to B [--accessible] [--json] (docs/interfaces.md):
// the shortest route between two landmarks, areas or names, with its instructions.
#include <iostream>

#include <nlohmann/json.hpp>

#include "config/building_loader.h"
#include "config/nav_json.h"
#include "core/route/route.h"
#include "tools/commands.h"

namespace camnav::tools {
namespace {

using nlohmann::json;

struct RouteArgs {
  std::string building, from, to;
  bool accessible = false, json = false;
};

int RunRoute(const RouteArgs& a) {
  const auto loaded = config::LoadBuildingFile(a.building);
  if (!loaded.ok()) {
    std::string message;
    for (const auto& e : loaded.errors) message += (message.empty() ? "" : "; ") + e.ToString();
    return ReportFailure("route", a.json, kBadInput, "BAD_BUILDING", a.building + ": " + message);
  }
  const Building& b = *loaded.building;
  size_t ends[2] = {0, 0};
  const std::string* names[2] = {&a.from, &a.to};
  for (int i = 0; i < 2; ++i) {
    const Destination d = FindDestination(b, *names[i]);
    if (!d.landmark) {
      return ReportFailure(
          "route", a.json, kBadInput, "UNKNOWN_DESTINATION",
          std::string(i == 0 ? "--from" : "--to") + ": " + UnknownPlaceMessage(*names[i], d));
    }
    ends[i] = *d.landmark;
  }
  RouteOptions options;
  options.accessible = a.accessible;
  const Route r = ShortestRoute(b, RouteGraph(b), ends[0], ends[1], options);
  if (!r.ok) return ReportFailure("route", a.json, kCannotDo, r.failure, r.message);
  if (a.json) {
    const json out = config::RouteJson(b, r);
    std::cout << out.dump() << "\n";
  } else {
    std::cout << static_cast<long>(std::lround(r.length_m)) << " m:\n";
    for (const Instruction& i : r.instructions) std::cout << "  " << i.text << "\n";
  }
  return kOk;
}

}  // namespace

void AddRouteCommand(CLI::App& app, CommandContext& context) {
  auto* cmd = app.add_subcommand("route", "Print the route between two places");
  auto a = std::make_shared<RouteArgs>();
  cmd->add_option("--building", a->building, "Building file")->required();
  cmd->add_option("--from", a->from, "Landmark, area or name")->required();
  cmd->add_option("--to", a->to, "Landmark, area or name")->required();
  cmd->add_flag("--accessible", a->accessible, "Step-free links only");
  cmd->add_flag("--json", a->json, "Print one JSON document");
  cmd->callback([&context, a] { context.exit_code = RunRoute(*a); });
}

}  // namespace camnav::tools
