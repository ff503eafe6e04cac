// Turn-by-turn guidance of one user along a route: where along it they are, the next action and
// the distance to it, re-planning when they leave it, arrival near the destination.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/route/route.h"

namespace camnav {

struct GuidanceOptions {
  double off_route_m = 3.0;  // further than this from the route: plan again from here
  double arrive_m = 2.0;     // this close to the destination: arrived

  std::optional<std::string> Check() const;
};

// A point of a route on a floor.
struct RoutePoint {
  size_t floor = 0;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
};

struct Guidance {
  std::string state;       // guiding, arrived, no-route
  bool replanned = false;  // the route changed with this update
  std::optional<Instruction> next;
  std::string text;          // the next instruction for where the user is now (SpokenText)
  double to_next_m = 0.0;    // along the route to the next instruction's landmark
  double remaining_m = 0.0;  // along the route to the destination
  std::string message;       // why there is no route
  // What is left of the route: the user's position, then the landmarks still ahead.
  std::vector<RoutePoint> ahead;
};

class Guide {
 public:
  Guide(const Building& building, const RouteGraph& graph, size_t destination,
        const RouteOptions& route_options = {}, const GuidanceOptions& options = {});

  Guidance Update(size_t floor, const Eigen::Vector2d& position);
  const Route& route() const { return route_; }

 private:
  // Distance along the route of the point nearest `position` on `floor`, and how far off it is.
  std::pair<double, double> Progress(size_t floor, const Eigen::Vector2d& position) const;

  const Building& building_;
  const RouteGraph& graph_;
  size_t destination_;
  RouteOptions route_options_;
  GuidanceOptions options_;
  Route route_;
  Eigen::Vector2d start_ = Eigen::Vector2d::Zero();  // where the route begins (the user, then)
  size_t start_floor_ = 0;
  std::vector<double> along_;  // distance along the route at each of its landmarks
  bool arrived_ = false;
};

}  // namespace camnav
