#include "core/route/route.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>

namespace camnav {
namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string Describe(const Building& b, size_t landmark) {
  const Landmark& l = b.landmarks()[landmark];
  if (!l.name.empty()) return l.name;
  if (l.area) return b.areas()[*l.area].name;
  return l.id;
}

std::string Metres(double m) {
  std::ostringstream out;
  out << static_cast<long>(std::lround(m)) << " m";
  return out.str();
}

// The instruction at landmark `here` for a walk from `from` through it to `to`; none when the
// way goes straight on.
std::optional<Instruction> Turn(const Building& b, const Eigen::Vector2d& from, size_t here,
                                const Eigen::Vector2d& to, double walked) {
  const Eigen::Vector2d in = b.landmarks()[here].position - from;
  const Eigen::Vector2d out = to - b.landmarks()[here].position;
  if (in.norm() < 1e-6 || out.norm() < 1e-6) return std::nullopt;
  const double turn = std::atan2(in.x() * out.y() - in.y() * out.x(), in.dot(out)) * 180.0 / M_PI;
  const std::string action = TurnAction(turn);
  if (action == "straight") return std::nullopt;
  const std::string text = action == "back"                  ? "turn around"
                           : action.rfind("slight-", 0) == 0 ? "bear " + action.substr(7)
                                                             : "turn " + action;
  const std::string phrase = text + " at " + Describe(b, here) + ".";
  return Instruction{action, here, walked, "In " + Metres(walked) + ", " + phrase, phrase};
}

// Instructions: at every crossing where the way turns, or changes floor, and on arrival; at the
// first landmark too when the walk to it comes from `approach` (on its floor), at least
// kMinApproachM away.
constexpr double kMinApproachM = 1.0;
std::vector<Instruction> Instructions(const Building& b, const Route& route,
                                      const std::optional<Eigen::Vector2d>& approach) {
  std::vector<Instruction> out;
  const size_t to = route.landmarks.back();
  if (approach && !route.links.empty()) {
    const Landmark& first = b.landmarks()[route.landmarks[0]];
    const Landmark& next = b.landmarks()[route.landmarks[1]];
    if (next.floor == first.floor && (first.position - *approach).norm() >= kMinApproachM) {
      if (auto turn = Turn(b, *approach, route.landmarks[0], next.position, 0.0)) {
        out.push_back(std::move(*turn));
      }
    }
  }
  if (route.links.empty()) {
    out.push_back({"arrive", to, 0.0, "You are at " + Describe(b, to) + ".",
                   "you arrive at " + Describe(b, to) + "."});
  }
  double walked = 0;
  for (size_t i = 0; i < route.links.size(); ++i) {
    const Link& link = b.links()[route.links[i]];
    walked += link.length_m;
    const size_t here = route.landmarks[i + 1];
    if (i + 1 == route.links.size()) {
      out.push_back({"arrive", here, walked,
                     "In " + Metres(walked) + ", you arrive at " + Describe(b, here) + ".",
                     "you arrive at " + Describe(b, here) + "."});
      break;
    }
    const Link& next = b.links()[route.links[i + 1]];
    const Landmark& a = b.landmarks()[route.landmarks[i]];
    const Landmark& c = b.landmarks()[here];
    const Landmark& d = b.landmarks()[route.landmarks[i + 2]];
    if (d.floor != c.floor) {
      const std::string kind = next.kind == "elevator" ? "elevator" : "stairs";
      const std::string phrase = "take the " + kind + " to " + b.floors()[d.floor].name + ".";
      out.push_back({kind, here, walked, "In " + Metres(walked) + ", " + phrase, phrase});
      walked = 0;
      continue;
    }
    if (a.floor != c.floor) continue;  // just arrived on this floor: the next turn counts
    if (auto turn = Turn(b, a.position, here, d.position, walked)) {
      out.push_back(std::move(*turn));
      walked = 0;
    }
  }
  return out;
}

}  // namespace

std::string SpokenText(const Instruction& i, double distance_m) {
  if (i.phrase.empty()) return i.text;
  if (distance_m < 2.0) return "Now " + i.phrase;
  return "In " + Metres(distance_m) + ", " + i.phrase;
}

RouteGraph::RouteGraph(const Building& b) : edges_(b.landmarks().size()) {
  for (size_t i = 0; i < b.links().size(); ++i) {
    const Link& l = b.links()[i];
    edges_[l.from].push_back({l.to, i, l.length_m, l.accessible});
    if (!l.oneway) edges_[l.to].push_back({l.from, i, l.length_m, l.accessible});
  }
}

std::string TurnAction(double turn_deg) {
  const double a = std::remainder(turn_deg, 360.0);
  const double m = std::abs(a);
  if (m < 20) return "straight";
  if (m > 150) return "back";
  const char* side = a > 0 ? "left" : "right";
  return m < 50 ? std::string("slight-") + side : std::string(side);
}

Route ShortestRoute(const Building& b, const RouteGraph& g, size_t from, size_t to,
                    const RouteOptions& options) {
  Route route;
  if (from >= g.size() || to >= g.size()) {
    route.failure = "UNKNOWN_LANDMARK";
    route.message = "no such landmark";
    return route;
  }
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(g.size(), inf);
  std::vector<std::optional<std::pair<size_t, size_t>>> previous(g.size());  // (landmark, link)
  using Item = std::pair<double, size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  dist[from] = 0;
  queue.push({0, from});
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d > dist[u]) continue;
    if (u == to) break;
    for (const RouteGraph::Edge& e : g.EdgesFrom(u)) {
      if (options.accessible && !e.accessible) continue;
      if (d + e.length_m < dist[e.to]) {
        dist[e.to] = d + e.length_m;
        previous[e.to] = {u, e.link};
        queue.push({dist[e.to], e.to});
      }
    }
  }
  if (!std::isfinite(dist[to])) {
    route.failure = "NO_ROUTE";
    route.message = "no " + std::string(options.accessible ? "step-free " : "") + "route from " +
                    Describe(b, from) + " to " + Describe(b, to);
    return route;
  }
  for (size_t v = to; v != from; v = previous[v]->first) {
    route.landmarks.push_back(v);
    route.links.push_back(previous[v]->second);
  }
  route.landmarks.push_back(from);
  std::reverse(route.landmarks.begin(), route.landmarks.end());
  std::reverse(route.links.begin(), route.links.end());
  route.length_m = dist[to];
  route.ok = true;
  route.instructions = Instructions(b, route, std::nullopt);
  return route;
}

Route RouteFromPosition(const Building& b, const RouteGraph& g, size_t floor,
                        const Eigen::Vector2d& position, size_t to, const RouteOptions& options) {
  // The nearest link on this floor the options allow.
  std::optional<size_t> nearest;
  double nearest_d = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < b.links().size(); ++i) {
    const Link& l = b.links()[i];
    const Landmark& a = b.landmarks()[l.from];
    const Landmark& c = b.landmarks()[l.to];
    if (a.floor != floor || c.floor != floor || (options.accessible && !l.accessible)) continue;
    const double d = DistanceToSegment(a.position, c.position, position);
    if (d < nearest_d) {
      nearest_d = d;
      nearest = i;
    }
  }
  // The ends reachable from the projection, with the walk to each.
  std::vector<std::pair<size_t, double>> starts;
  Eigen::Vector2d approach = position;  // where the walk to the first landmark comes from
  if (nearest) {
    const Link& l = b.links()[*nearest];
    const Eigen::Vector2d a = b.landmarks()[l.from].position, c = b.landmarks()[l.to].position;
    const double along =
        std::clamp((position - a).dot(c - a) / std::max(1e-12, (c - a).squaredNorm()), 0.0, 1.0);
    approach = a + along * (c - a);
    starts.emplace_back(l.to, nearest_d + (1 - along) * l.length_m);
    if (!l.oneway) starts.emplace_back(l.from, nearest_d + along * l.length_m);
  } else {
    for (size_t i = 0; i < b.landmarks().size(); ++i) {
      if (b.landmarks()[i].floor != floor) continue;
      const double d = (b.landmarks()[i].position - position).norm();
      if (starts.empty() || d < starts[0].second) starts = {{i, d}};
    }
  }
  Route best;
  best.failure = "NO_ROUTE";
  best.message = "no landmark on this floor to start from";
  for (const auto& [start, walk] : starts) {
    Route r = ShortestRoute(b, g, start, to, options);
    if (!r.ok) {
      if (!best.ok) best = r;
      continue;
    }
    // Along the link to its end, the way may turn there already.
    r.instructions = Instructions(b, r, approach);
    r.length_m += walk;
    if (!r.instructions.empty()) {
      Instruction& first = r.instructions.front();
      first.distance_m += walk;
      first.text = "In " + Metres(first.distance_m) + ", " + first.phrase;
    }
    if (!best.ok || r.length_m < best.length_m) best = std::move(r);
  }
  return best;
}

std::string UnknownPlaceMessage(std::string_view query, const Destination& found) {
  std::string message = "nothing is called \"" + std::string(query) + "\"";
  for (size_t i = 0; i < found.suggestions.size(); ++i) {
    message += (i ? ", \"" : "; did you mean \"") + found.suggestions[i] + "\"";
  }
  return found.suggestions.empty() ? message : message + "?";
}

size_t EditDistance(std::string_view a_in, std::string_view b_in) {
  const std::string a = Lower(a_in), b = Lower(b_in);
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

Destination FindDestination(const Building& b, std::string_view query) {
  Destination out;
  // The landmark standing for an area: its named landmark, else the one nearest its centre.
  auto area_landmark = [&b](size_t area) -> std::optional<size_t> {
    std::optional<size_t> best;
    double best_d = std::numeric_limits<double>::infinity();
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const auto& p : b.areas()[area].polygon) centre += p;
    centre /= static_cast<double>(std::max<size_t>(1, b.areas()[area].polygon.size()));
    for (size_t i = 0; i < b.landmarks().size(); ++i) {
      const Landmark& l = b.landmarks()[i];
      if (l.floor != b.areas()[area].floor) continue;
      const bool inside = l.area == area || PolygonContains(b.areas()[area].polygon, l.position);
      if (!inside) continue;
      const double d = (l.position - centre).norm() - (l.name.empty() ? 0.0 : 1e6);
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    return best;
  };
  // Candidates: (name as users see it, landmark).
  std::vector<std::pair<std::string, size_t>> names;
  for (size_t i = 0; i < b.landmarks().size(); ++i) {
    names.emplace_back(b.landmarks()[i].id, i);
    if (!b.landmarks()[i].name.empty()) names.emplace_back(b.landmarks()[i].name, i);
  }
  for (size_t a = 0; a < b.areas().size(); ++a) {
    if (const auto l = area_landmark(a)) {
      names.emplace_back(b.areas()[a].id, *l);
      if (!b.areas()[a].name.empty()) names.emplace_back(b.areas()[a].name, *l);
    }
  }
  const std::string q = Lower(query);
  for (const auto& [name, l] : names) {
    if (Lower(name) == q) {
      out.landmark = l;
      return out;
    }
  }
  std::vector<std::pair<size_t, std::string>> scored;
  for (const auto& [name, l] : names) scored.emplace_back(EditDistance(name, q), name);
  std::sort(scored.begin(), scored.end());
  const size_t limit = q.size() <= 4 ? 1 : 2;
  if (!scored.empty() && scored[0].first <= limit &&
      (scored.size() == 1 || scored[1].first > scored[0].first ||
       Lower(scored[1].second) == Lower(scored[0].second))) {
    for (const auto& [name, l] : names) {
      if (name == scored[0].second) {
        out.landmark = l;
        return out;
      }
    }
  }
  for (const auto& [d, name] : scored) {
    if (out.suggestions.size() == 3) break;
    if (std::find(out.suggestions.begin(), out.suggestions.end(), name) == out.suggestions.end()) {
      out.suggestions.push_back(name);
    }
  }
  return out;
}

}  // namespace camnav
