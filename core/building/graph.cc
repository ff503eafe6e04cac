#include "core/building/graph.h"

#include <algorithm>
#include <numeric>

namespace camnav {

std::vector<std::vector<size_t>> ConnectedComponents(
    size_t num_nodes, const std::vector<std::pair<size_t, size_t>>& edges) {
  std::vector<size_t> parent(num_nodes);
  std::iota(parent.begin(), parent.end(), size_t{0});
  auto find = [&parent](size_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  };
  for (const auto& [a, b] : edges) {
    if (a >= num_nodes || b >= num_nodes) continue;
    const size_t ra = find(a);
    const size_t rb = find(b);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  }
  std::vector<std::vector<size_t>> by_root(num_nodes);
  for (size_t i = 0; i < num_nodes; ++i) by_root[find(i)].push_back(i);
  std::vector<std::vector<size_t>> components;
  for (auto& c : by_root) {
    if (!c.empty()) components.push_back(std::move(c));
  }
  std::stable_sort(components.begin(), components.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return components;
}

}  // namespace camnav
