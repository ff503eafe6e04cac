#include "core/route/guide.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geometry/polygon.h"

namespace camnav {

std::optional<std::string> GuidanceOptions::Check() const {
  if (!(off_route_m > 0)) return "off_route_m must be > 0";
  if (!(arrive_m > 0)) return "arrive_m must be > 0";
  return std::nullopt;
}

Guide::Guide(const Building& building, const RouteGraph& graph, size_t destination,
             const RouteOptions& route_options, const GuidanceOptions& options)
    : building_(building),
      graph_(graph),
      destination_(destination),
      route_options_(route_options),
      options_(options) {}

std::pair<double, double> Guide::Progress(size_t floor, const Eigen::Vector2d& p) const {
  double best_off = std::numeric_limits<double>::infinity(), best_along = 0.0;
  // The walk from where the route was planned to its first landmark, then its links.
  const auto& lm = building_.landmarks();
  auto consider = [&](size_t seg_floor, const Eigen::Vector2d& a, const Eigen::Vector2d& c,
                      double along_a, double along_c) {
    if (seg_floor != floor) return;
    const double off = DistanceToSegment(a, c, p);
    if (off < best_off) {
      const double t =
          std::clamp((p - a).dot(c - a) / std::max(1e-12, (c - a).squaredNorm()), 0.0, 1.0);
      best_off = off;
      best_along = along_a + t * (along_c - along_a);
    }
  };
  consider(start_floor_, start_, lm[route_.landmarks[0]].position, 0.0, along_[0]);
  for (size_t i = 0; i + 1 < route_.landmarks.size(); ++i) {
    const Landmark& a = lm[route_.landmarks[i]];
    const Landmark& c = lm[route_.landmarks[i + 1]];
    if (a.floor == c.floor) consider(a.floor, a.position, c.position, along_[i], along_[i + 1]);
  }
  return {best_along, best_off};
}

Guidance Guide::Update(size_t floor, const Eigen::Vector2d& position) {
  Guidance g;
  const Landmark& goal = building_.landmarks()[destination_];
  if (arrived_ || (goal.floor == floor && (goal.position - position).norm() <= options_.arrive_m)) {
    arrived_ = true;
    g.state = "arrived";
    g.next = Instruction{"arrive", destination_, 0.0, "You have arrived.", ""};
    g.text = g.next->text;
    return g;
  }
  auto plan = [&] {
    route_ = RouteFromPosition(building_, graph_, floor, position, destination_, route_options_);
    start_ = position;
    start_floor_ = floor;
    along_.clear();
    g.replanned = true;
    if (!route_.ok) return;
    // The walk to the first landmark is what the route's length has beyond its links.
    double links = 0;
    for (size_t l : route_.links) links += building_.links()[l].length_m;
    along_.push_back(route_.length_m - links);
    for (size_t l : route_.links) along_.push_back(along_.back() + building_.links()[l].length_m);
  };
  if (!route_.ok) plan();
  if (route_.ok) {
    const auto [along, off] = Progress(floor, position);
    if (off > options_.off_route_m) plan();
  }
  if (!route_.ok) {
    g.state = "no-route";
    g.message = route_.message;
    return g;
  }
  const auto [along, off] = Progress(floor, position);
  (void)off;
  g.state = "guiding";
  g.remaining_m = std::max(0.0, along_.back() - along);
  g.ahead.push_back({floor, position});
  for (size_t i = 0; i < route_.landmarks.size(); ++i) {
    if (along_[i] <= along + 1e-9) continue;
    const Landmark& l = building_.landmarks()[route_.landmarks[i]];
    g.ahead.push_back({l.floor, l.position});
  }
  for (const Instruction& i : route_.instructions) {
    const auto it = std::find(route_.landmarks.begin(), route_.landmarks.end(), i.at_landmark);
    const double at = along_[static_cast<size_t>(it - route_.landmarks.begin())];
    if (at > along + 0.5 || &i == &route_.instructions.back()) {
      g.next = i;
      g.to_next_m = std::max(0.0, at - along);
      g.text = SpokenText(i, g.to_next_m);
      break;
    }
  }
  return g;
}

}  // namespace camnav
