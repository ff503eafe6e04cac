// Connectivity of an undirected graph given as an edge list; used to check the landmark graph.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace camnav {

// Groups nodes 0..num_nodes-1 into connected components, each sorted, the largest first
// (ties: by lowest node).
std::vector<std::vector<size_t>> ConnectedComponents(
    size_t num_nodes, const std::vector<std::pair<size_t, size_t>>& edges);

}  // namespace camnav
