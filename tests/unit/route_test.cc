// Routes: Dijkstra against a brute-force reference on random graphs, the step-free and one-way
// rules, instructions, and destinations by name with typos.
#include "core/route/route.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace camnav {
namespace {

Building RandomBuilding(uint64_t seed, size_t n, size_t links) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 50);
  BuildingData d;
  d.id = "random";
  d.floors.push_back({"F", "Floor", 0, 3, std::nullopt});
  for (size_t i = 0; i < n; ++i) {
    d.landmarks.push_back({"l" + std::to_string(i), "", "", 0, {u(rng), u(rng)}, std::nullopt});
  }
  for (size_t k = 0; k < links; ++k) {
    const size_t a = rng() % n, b = rng() % n;
    if (a == b) continue;
    Link l;
    l.from = a;
    l.to = b;
    l.length_m = (d.landmarks[a].position - d.landmarks[b].position).norm() + 0.1;
    l.accessible = rng() % 4 != 0;
    l.oneway = rng() % 5 == 0;
    d.links.push_back(l);
  }
  return Building(std::move(d));
}

// Floyd-Warshall over the same rules.
std::vector<std::vector<double>> AllPairs(const Building& b, bool accessible) {
  const size_t n = b.landmarks().size();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> d(n, std::vector<double>(n, inf));
  for (size_t i = 0; i < n; ++i) d[i][i] = 0;
  for (const Link& l : b.links()) {
    if (accessible && !l.accessible) continue;
    d[l.from][l.to] = std::min(d[l.from][l.to], l.length_m);
    if (!l.oneway) d[l.to][l.from] = std::min(d[l.to][l.from], l.length_m);
  }
  for (size_t k = 0; k < n; ++k) {
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = 0; j < n; ++j) d[i][j] = std::min(d[i][j], d[i][k] + d[k][j]);
    }
  }
  return d;
}

TEST(ShortestRoute, AgreesWithBruteForceOnRandomGraphs) {
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const Building b = RandomBuilding(seed, 25, 60);
    const RouteGraph g(b);
    for (bool accessible : {false, true}) {
      const auto reference = AllPairs(b, accessible);
      for (size_t from = 0; from < 25; from += 3) {
        for (size_t to = 0; to < 25; to += 2) {
          RouteOptions options;
          options.accessible = accessible;
          const Route r = ShortestRoute(b, g, from, to, options);
          if (!std::isfinite(reference[from][to])) {
            EXPECT_FALSE(r.ok);
            EXPECT_EQ(r.failure, "NO_ROUTE");
            continue;
          }
          ASSERT_TRUE(r.ok) << r.message;
          EXPECT_NEAR(r.length_m, reference[from][to], 1e-9);
          // The route itself obeys the rules and adds up.
          double sum = 0;
          for (size_t i = 0; i < r.links.size(); ++i) {
            const Link& l = b.links()[r.links[i]];
            sum += l.length_m;
            EXPECT_TRUE(!accessible || l.accessible);
            const bool forward = l.from == r.landmarks[i] && l.to == r.landmarks[i + 1];
            const bool backward = l.to == r.landmarks[i] && l.from == r.landmarks[i + 1];
            EXPECT_TRUE(forward || (backward && !l.oneway));
          }
          EXPECT_NEAR(sum, r.length_m, 1e-9);
        }
      }
    }
  }
}

Building Corridor() {
  // A -- B -- C, with C -- D going left, and stairs from B to E upstairs; B -> F one way.
  BuildingData d;
  d.id = "corridor";
  d.floors.push_back({"G", "Ground floor", 0, 3, std::nullopt});
  d.floors.push_back({"1", "First floor", 3, 3, std::nullopt});
  d.areas.push_back({"cafe", "Cafe", "food", 0, {{18, 8}, {22, 8}, {22, 12}, {18, 12}}});
  d.landmarks = {{"a", "Main door", "", 0, {0, 0}, std::nullopt},
                 {"b", "", "", 0, {10, 0}, std::nullopt},
                 {"c", "", "", 0, {20, 0}, std::nullopt},
                 {"d", "", "", 0, {20, 10}, size_t{0}},
                 {"e", "Library", "", 1, {10, 0}, std::nullopt},
                 {"f", "Exit", "", 0, {10, -10}, std::nullopt}};
  auto link = [](size_t a, size_t b, double len, bool accessible, bool oneway, std::string kind) {
    Link l;
    l.from = a;
    l.to = b;
    l.length_m = len;
    l.accessible = accessible;
    l.oneway = oneway;
    l.kind = std::move(kind);
    return l;
  };
  d.links = {link(0, 1, 10, true, false, ""), link(1, 2, 10, true, false, ""),
             link(2, 3, 10, true, false, ""), link(1, 4, 6, false, false, "stairs"),
             link(1, 5, 10, true, true, "")};
  return Building(std::move(d));
}

TEST(ShortestRoute, InstructionsNameTurnsFloorsAndArrival) {
  const Building b = Corridor();
  const RouteGraph g(b);
  const Route to_cafe = ShortestRoute(b, g, 0, 3);
  ASSERT_TRUE(to_cafe.ok);
  ASSERT_EQ(to_cafe.instructions.size(), 2u);
  EXPECT_EQ(to_cafe.instructions[0].action, "left");
  EXPECT_DOUBLE_EQ(to_cafe.instructions[0].distance_m, 20.0);
  EXPECT_EQ(to_cafe.instructions[1].action, "arrive");
  EXPECT_EQ(to_cafe.instructions[1].text, "In 10 m, you arrive at Cafe.");
  const Route upstairs = ShortestRoute(b, g, 0, 4);
  ASSERT_TRUE(upstairs.ok);
  EXPECT_EQ(upstairs.instructions[0].action, "stairs");
  EXPECT_NE(upstairs.instructions[0].text.find("First floor"), std::string::npos);
  RouteOptions step_free;
  step_free.accessible = true;
  const Route none = ShortestRoute(b, g, 0, 4, step_free);
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.message.find("step-free"), std::string::npos);
  EXPECT_TRUE(ShortestRoute(b, g, 0, 5).ok);   // one way: in
  EXPECT_FALSE(ShortestRoute(b, g, 5, 0).ok);  // and not back
  EXPECT_EQ(ShortestRoute(b, g, 0, 99).failure, "UNKNOWN_LANDMARK");
}

TEST(TurnAction, SplitsTheCircle) {
  EXPECT_EQ(TurnAction(0), "straight");
  EXPECT_EQ(TurnAction(-15), "straight");
  EXPECT_EQ(TurnAction(30), "slight-left");
  EXPECT_EQ(TurnAction(-40), "slight-right");
  EXPECT_EQ(TurnAction(90), "left");
  EXPECT_EQ(TurnAction(-100), "right");
  EXPECT_EQ(TurnAction(175), "back");
  EXPECT_EQ(TurnAction(-190), "back");
}

TEST(FindDestination, ByIdNameAreaCaseAndTypos) {
  const Building b = Corridor();
  EXPECT_EQ(FindDestination(b, "e").landmark, 4u);
  EXPECT_EQ(FindDestination(b, "LIBRARY").landmark, 4u);
  EXPECT_EQ(FindDestination(b, "Librray").landmark, 4u);  // a transposition
  EXPECT_EQ(FindDestination(b, "cafe").landmark, 3u);     // an area, by its landmark
  EXPECT_EQ(FindDestination(b, "Caffe").landmark, 3u);
  const Destination unknown = FindDestination(b, "swimming pool");
  EXPECT_FALSE(unknown.landmark);
  EXPECT_FALSE(unknown.suggestions.empty());
  EXPECT_LE(unknown.suggestions.size(), 3u);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("ab", "BA"), 1u);
}

}  // namespace
}  // namespace camnav

namespace camnav {
namespace {

TEST(RouteFromPosition, JoinsTheNearestLinkAndKeepsItsRules) {
  const Building b = Corridor();
  const RouteGraph g(b);
  // Standing beside the corridor between a (0,0) and b (10,0), 1 m off, at x = 4.
  const Route r = RouteFromPosition(b, g, 0, {4, 1}, 3);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.landmarks.front(), 1u);  // joins at b, the way to the cafe
  EXPECT_NEAR(r.length_m, 1 + 6 + 10 + 10, 1e-9);
  const Route back = RouteFromPosition(b, g, 0, {4, 1}, 0);
  ASSERT_TRUE(back.ok);
  EXPECT_NEAR(back.length_m, 1 + 4 + 0, 1e-9);  // straight to a
  ASSERT_EQ(back.instructions.size(), 1u);
  EXPECT_EQ(back.instructions[0].action, "arrive");
  EXPECT_NEAR(back.instructions[0].distance_m, 5.0, 1e-9);
  // On the one-way link b -> f, only forwards.
  const Route oneway = RouteFromPosition(b, g, 0, {10.5, -5}, 1);
  EXPECT_FALSE(oneway.ok);
  EXPECT_TRUE(RouteFromPosition(b, g, 0, {10.5, -5}, 5).ok);
}

// Walking along a link towards the landmark where the way turns: that turn is the first
// instruction (the route starts there, the walk to it gives the direction).
TEST(RouteFromPosition, TheTurnWhereTheRouteJoinsIsAnInstruction) {
  const Building b = Corridor();
  const RouteGraph g(b);
  const Route r = RouteFromPosition(b, g, 0, {15, 0.5}, 3);  // on b-c, to the cafe past c
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.landmarks.front(), 2u);
  ASSERT_EQ(r.instructions.size(), 2u);
  EXPECT_EQ(r.instructions[0].action, "left");
  EXPECT_EQ(r.instructions[0].at_landmark, 2u);
  EXPECT_NEAR(r.instructions[0].distance_m, 0.5 + 5, 1e-9);
  EXPECT_EQ(r.instructions[0].text, "In 6 m, turn left at c.");
  EXPECT_EQ(r.instructions[1].action, "arrive");
  EXPECT_NEAR(r.instructions[1].distance_m, 10, 1e-9);
  // Standing at the landmark itself there is no way in to turn from.
  const Route at_c = RouteFromPosition(b, g, 0, {19.5, 0}, 3);
  ASSERT_TRUE(at_c.ok);
  EXPECT_EQ(at_c.instructions.front().action, "arrive");
}

}  // namespace
}  // namespace camnav

#include "core/route/guide.h"

namespace camnav {
namespace {

TEST(Guide, WalksTheCorridorTurnsAndArrives) {
  const Building b = Corridor();
  const RouteGraph g(b);
  Guide guide(b, g, 3);  // to the cafe: along x to (20, 0), then left up to (20, 10)
  Guidance first = guide.Update(0, {0.5, 0.2});
  ASSERT_EQ(first.state, "guiding");
  EXPECT_TRUE(first.replanned);
  EXPECT_EQ(first.next->action, "left");
  EXPECT_NEAR(first.to_next_m, 19.5, 0.3);
  EXPECT_NEAR(first.remaining_m, 29.5, 0.3);
  const Guidance middle = guide.Update(0, {12, 0.5});
  EXPECT_FALSE(middle.replanned);
  EXPECT_EQ(middle.next->action, "left");
  EXPECT_NEAR(middle.to_next_m, 8.0, 0.1);
  const Guidance turned = guide.Update(0, {20.3, 4});
  EXPECT_EQ(turned.next->action, "arrive");
  EXPECT_NEAR(turned.to_next_m, 6.0, 0.1);
  EXPECT_EQ(guide.Update(0, {20, 8.5}).state, "arrived");
  EXPECT_EQ(guide.Update(0, {0, 0}).state, "arrived");  // arrival is final
}

TEST(Guide, ReplansWhenTheUserLeavesTheRoute) {
  const Building b = Corridor();
  const RouteGraph g(b);
  Guide guide(b, g, 3);
  guide.Update(0, {2, 0});
  const Guidance off = guide.Update(0, {10, -8});  // wandered down the one-way link b -> f
  EXPECT_TRUE(off.replanned);
  EXPECT_EQ(off.state, "no-route");  // f is a dead end one way: no way back
  Guide upstairs(b, g, 4, RouteOptions{true});
  const Guidance none = upstairs.Update(0, {1, 0});
  EXPECT_EQ(none.state, "no-route");
  EXPECT_NE(none.message.find("step-free"), std::string::npos);
}

}  // namespace
}  // namespace camnav
