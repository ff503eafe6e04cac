// camnavd's storage in one SQLite file (WAL, full sync, every write a transaction): the building
// versions (the file's text as uploaded, which one is active). One connection, serialised by a
// mutex: the storage is its only owner. No camera or phone frame is ever written.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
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

 private:
  explicit Storage(sqlite3* db) : db_(db) {}
  bool Exec(const char* sql, std::string& error);

  std::mutex mutex_;
  sqlite3* db_;
};

}  // namespace camnav::server
