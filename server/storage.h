// camnavd's storage in one SQLite file (WAL, full sync, every write a transaction): the building
// versions (the file's text as uploaded, which one is active). One connection, serialised by a
// mutex: the storage is its only owner. No camera or phone frame is ever written.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

struct sqlite3;

namespace camnav::server {

struct BuildingVersion {
  int64_t version = 0;
  std::string building_id;
  std::string sha256;  // of the text
  int64_t size_bytes = 0;
  int64_t created_unix = 0;
  bool active = false;
};

// One point of a session's trajectory.
struct TrackPoint {
  double t_s = 0.0;
  std::string state;
  std::string floor;  // empty when the position is unknown
  double x = 0.0, y = 0.0;
};

// One point of a building version's semantic map (its area is found again on loading).
struct StoredPoint {
  std::string floor;
  std::array<double, 3> position{};   // floor frame, metres
  std::array<double, 3> seen_from{};  // a camera centre that saw it
};

class Storage {
 public:
  // Opens (creating) the database at `path`; null with `error` set when it cannot.
  static std::unique_ptr<Storage> Open(const std::string& path, std::string& error);
  ~Storage();
  Storage(const Storage&) = delete;
  Storage& operator=(const Storage&) = delete;

  // Stores a new version and makes it the active one, in one transaction. Text already stored
  // as the active version is not stored again: that version is returned.
  std::optional<int64_t> AddBuildingVersion(const std::string& building_id, const std::string& text,
                                            std::string& error);
  // Makes an existing version the active one.
  bool ActivateBuildingVersion(int64_t version, std::string& error);
  std::vector<BuildingVersion> BuildingVersions(std::string& error);
  // The active version and its text; empty when none is stored.
  std::optional<std::pair<BuildingVersion, std::string>> ActiveBuilding(std::string& error);
  std::optional<std::string> BuildingText(int64_t version, std::string& error);

  // A session's summary (created or updated) and more of its trajectory, in one transaction.
  bool RecordSession(const std::string& id, int64_t building_version, const std::string& state,
                     int64_t frames, const std::vector<TrackPoint>& points, std::string& error);
  // Deletes sessions (and their trajectories) last updated before `before_unix`; how many.
  int64_t ExpireSessions(int64_t before_unix, std::string& error);
  int64_t SessionCount(std::string& error);

  // The semantic map's points of a building version: more of them (one transaction), and the
  // first `max_points` stored.
  bool AddSemanticPoints(int64_t building_version, const std::vector<StoredPoint>& points,
                         std::string& error);
  std::vector<StoredPoint> SemanticPoints(int64_t building_version, size_t max_points,
                                          std::string& error);

 private:
  explicit Storage(sqlite3* db) : db_(db) {}
  bool Exec(const char* sql, std::string& error);
  // Ends the open transaction without its changes; `error` is `why`, or SQLite's last error.
  bool Rollback(std::string& error, std::string why = "");
  // Makes `version` the only active one (inside a transaction).
  bool SetActive(int64_t version);

  std::mutex mutex_;
  sqlite3* db_;
};

// Runs writes to the storage in order on a thread of its own, so that no I/O or vision thread
// waits for the disk. The queue is bounded: writes beyond max_pending are dropped and counted.
class StorageWriter {
 public:
  explicit StorageWriter(std::shared_ptr<Storage> storage, size_t max_pending = 1000);
  ~StorageWriter();  // runs what is queued, then ends
  StorageWriter(const StorageWriter&) = delete;
  StorageWriter& operator=(const StorageWriter&) = delete;

  void Post(std::function<void(Storage&)> write);
  int64_t dropped() const;

 private:
  std::shared_ptr<Storage> storage_;
  size_t max_pending_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void(Storage&)>> queue_;
  bool stop_ = false;
  int64_t dropped_ = 0;
  std::thread thread_;
};

}  // namespace camnav::server
