// Routes over a building's landmark graph (iSAT section 5.2): Dijkstra with step-free
// (`accessible`) and one-way rules, destinations by landmark id, area id or name (tolerating case
// and small typos, with suggestions when nothing matches), and turn-by-turn instructions.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/building/building.h"

namespace camnav {

// The graph of one building version, built once and shared.
class RouteGraph {
 public:
  explicit RouteGraph(const Building& building);

  struct Edge {
    size_t to = 0;
    size_t link = 0;
    double length_m = 0.0;
    bool accessible = true;
  };
  const std::vector<Edge>& EdgesFrom(size_t landmark) const { return edges_[landmark]; }
  size_t size() const { return edges_.size(); }

 private:
  std::vector<std::vector<Edge>> edges_;
};

struct RouteOptions {
  bool accessible = false;  // only links marked accessible (no stairs)
};

struct Instruction {
  std::string action;  // straight, slight-left, left, ..., stairs, elevator, arrive
  size_t at_landmark = 0;
  double distance_m = 0.0;  // from the previous instruction's landmark to this one
  std::string text;         // one short sentence, for speech
  std::string phrase;       // what to do there ("turn left at Corridor."), without the distance
};

// The instruction's sentence for a user `distance_m` away from where it applies: "In 12 m,
// turn left at Corridor.", or "Now turn left at Corridor." within 2 m.
std::string SpokenText(const Instruction& instruction, double distance_m);

struct Route {
  bool ok = false;
  std::string failure;  // NO_ROUTE, UNKNOWN_LANDMARK
  std::string message;
  std::vector<size_t> landmarks;  // from start to destination
  std::vector<size_t> links;
  double length_m = 0.0;
  std::vector<Instruction> instructions;
};

Route ShortestRoute(const Building& building, const RouteGraph& graph, size_t from, size_t to,
                    const RouteOptions& options = {});

// From where the user stands: the projection of `position` onto the nearest link of `floor`
// (walked to either end the link allows), or the nearest landmark when the floor has no links.
// The route's length includes the walk from `position`; its first landmark is where it joins
// the graph.
Route RouteFromPosition(const Building& building, const RouteGraph& graph, size_t floor,
                        const Eigen::Vector2d& position, size_t to,
                        const RouteOptions& options = {});

// A destination as users name it: a landmark id, an area id or name (its named landmark, else
// the landmark nearest its centre), or a landmark's name; case-insensitive, and within two typos
// when nothing matches exactly.
struct Destination {
  std::optional<size_t> landmark;
  std::vector<std::string> suggestions;  // when empty: the closest names, best first
};
Destination FindDestination(const Building& building, std::string_view query);
// `nothing is called "QUERY"; did you mean "A", "B"?` for a query FindDestination did not find.
std::string UnknownPlaceMessage(std::string_view query, const Destination& found);

// Edit distance with transpositions (optimal string alignment), case-insensitive.
size_t EditDistance(std::string_view a, std::string_view b);

// The action for a turn of `turn_deg` (counter-clockwise positive) at a crossing.
std::string TurnAction(double turn_deg);

}  // namespace camnav
