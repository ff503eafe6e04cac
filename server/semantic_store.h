// The semantic map of one served building version, built from its sessions' maps: every session
// adds its labelled points when it ends (and every 10 s while it runs); points closer than a
// voxel (5 cm) to one already there replace it. Bounded; thread-safe. Kept in SQLite with
// --data (the points; labels are found again from the building's areas).
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/semantic/semantic_map.h"
#include "server/storage.h"

namespace camnav::server {

class SemanticStore {
 public:
  explicit SemanticStore(std::shared_ptr<const Building> building, double voxel_m = 0.05,
                         size_t max_points = 200000);

  // Merges a session's points; returns the ones new to the store (to be written to storage).
  std::vector<StoredPoint> Merge(const SemanticMap& session);
  // Points read back from storage.
  void Load(const std::vector<StoredPoint>& points);

  // SemanticMapJson of the store, on `floor` and in `area` when given.
  nlohmann::json Json(std::optional<size_t> floor, std::optional<size_t> area,
                      size_t max_points) const;
  size_t size() const;

 private:
  bool Add(const SemanticPoint& point);

  std::shared_ptr<const Building> building_;
  double voxel_m_;
  mutable std::mutex mutex_;
  SemanticMap map_;  // keyed by voxel
};

}  // namespace camnav::server
