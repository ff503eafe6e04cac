#include "server/storage.h"

#include <chrono>

#include <sqlite3.h>

#include "server/sha256.h"

namespace camnav::server {
namespace {

// A prepared statement, finalised when it goes out of scope.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) { sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  sqlite3_stmt* get() { return stmt_; }
  bool ok() const { return stmt_ != nullptr; }
  void Bind(int i, int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
  void Bind(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  }
  int Step() { return sqlite3_step(stmt_); }
  int64_t Int(int i) { return sqlite3_column_int64(stmt_, i); }
  std::string Text(int i) {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, i));
    return p ? std::string(p, static_cast<size_t>(sqlite3_column_bytes(stmt_, i))) : "";
  }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS building_versions (
  version INTEGER PRIMARY KEY AUTOINCREMENT,
  building_id TEXT NOT NULL,
  sha256 TEXT NOT NULL,
  text TEXT NOT NULL,
  created_unix INTEGER NOT NULL,
  active INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX IF NOT EXISTS building_versions_active ON building_versions(active);
CREATE TABLE IF NOT EXISTS sessions (
  id TEXT PRIMARY KEY,
  building_version INTEGER NOT NULL,
  started_unix INTEGER NOT NULL,
  updated_unix INTEGER NOT NULL,
  state TEXT NOT NULL,
  frames INTEGER NOT NULL
);
CREATE INDEX IF NOT EXISTS sessions_updated ON sessions(updated_unix);
CREATE TABLE IF NOT EXISTS trajectory_points (
  session TEXT NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
  t REAL NOT NULL,
  state TEXT NOT NULL,
  floor TEXT,
  x REAL,
  y REAL
);
CREATE INDEX IF NOT EXISTS trajectory_points_session ON trajectory_points(session);
CREATE TABLE IF NOT EXISTS semantic_points (
  building_version INTEGER NOT NULL,
  floor TEXT NOT NULL,
  x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
  seen_x REAL NOT NULL, seen_y REAL NOT NULL, seen_z REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS semantic_points_version ON semantic_points(building_version);
)sql";

int64_t NowUnix() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

constexpr const char* kVersionColumns =
    "SELECT version, building_id, sha256, length(text), created_unix, active FROM "
    "building_versions";

BuildingVersion ReadVersion(Statement& s) {
  return {s.Int(0), s.Text(1), s.Text(2), s.Int(3), s.Int(4), s.Int(5) != 0};
}

}  // namespace

std::unique_ptr<Storage> Storage::Open(const std::string& path, std::string& error) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    error = "cannot open " + path + ": " + (db ? sqlite3_errmsg(db) : "out of memory");
    sqlite3_close(db);
    return nullptr;
  }
  std::unique_ptr<Storage> s(new Storage(db));
  sqlite3_busy_timeout(db, 5000);
  if (!s->Exec("PRAGMA journal_mode=WAL", error) || !s->Exec("PRAGMA synchronous=FULL", error) ||
      !s->Exec("PRAGMA foreign_keys=ON", error) || !s->Exec(kSchema, error)) {
    error = path + ": " + error;
    return nullptr;
  }
  Statement check(db, "PRAGMA quick_check");
  if (!check.ok() || check.Step() != SQLITE_ROW || check.Text(0) != "ok") {
    error = path + ": the database fails its integrity check";
    return nullptr;
  }
  return s;
}

Storage::~Storage() { sqlite3_close(db_); }

bool Storage::Rollback(std::string& error, std::string why) {
  error = why.empty() ? sqlite3_errmsg(db_) : std::move(why);
  std::string ignored;
  Exec("ROLLBACK", ignored);
  return false;
}

bool Storage::SetActive(int64_t version) {
  Statement clear(db_, "UPDATE building_versions SET active = 0 WHERE active = 1");
  Statement set(db_, "UPDATE building_versions SET active = 1 WHERE version = ?");
  set.Bind(1, version);
  return clear.ok() && set.ok() && clear.Step() == SQLITE_DONE && set.Step() == SQLITE_DONE;
}

bool Storage::Exec(const char* sql, std::string& error) {
  char* message = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    error = message ? message : "SQLite error";
    sqlite3_free(message);
    return false;
  }
  return true;
}

std::optional<int64_t> Storage::AddBuildingVersion(const std::string& building_id,
                                                   const std::string& text, std::string& error) {
  const std::lock_guard lock(mutex_);
  const std::string digest = Sha256Hex(text);
  if (!Exec("BEGIN IMMEDIATE", error)) return std::nullopt;
  {
    Statement same(db_, "SELECT version FROM building_versions WHERE active = 1 AND sha256 = ?");
    same.Bind(1, digest);
    if (same.ok() && same.Step() == SQLITE_ROW) {
      const int64_t version = same.Int(0);
      Exec("COMMIT", error);
      return version;
    }
  }
  Statement insert(db_,
                   "INSERT INTO building_versions (building_id, sha256, text, created_unix, "
                   "active) VALUES (?, ?, ?, ?, 0)");
  insert.Bind(1, building_id);
  insert.Bind(2, digest);
  insert.Bind(3, text);
  insert.Bind(4, NowUnix());
  const bool inserted = insert.ok() && insert.Step() == SQLITE_DONE;
  const int64_t version = sqlite3_last_insert_rowid(db_);
  if (!inserted || !SetActive(version)) {
    Rollback(error);
    return std::nullopt;
  }
  if (!Exec("COMMIT", error)) return std::nullopt;
  return version;
}

bool Storage::ActivateBuildingVersion(int64_t version, std::string& error) {
  const std::lock_guard lock(mutex_);
  if (!Exec("BEGIN IMMEDIATE", error)) return false;
  Statement exists(db_, "SELECT 1 FROM building_versions WHERE version = ?");
  exists.Bind(1, version);
  if (!exists.ok() || exists.Step() != SQLITE_ROW) {
    return Rollback(error, "no version " + std::to_string(version));
  }
  if (!SetActive(version)) return Rollback(error);
  return Exec("COMMIT", error);
}

std::vector<BuildingVersion> Storage::BuildingVersions(std::string& error) {
  const std::lock_guard lock(mutex_);
  std::vector<BuildingVersion> out;
  Statement s(db_, (std::string(kVersionColumns) + " ORDER BY version").c_str());
  if (!s.ok()) {
    error = sqlite3_errmsg(db_);
    return out;
  }
  while (s.Step() == SQLITE_ROW) out.push_back(ReadVersion(s));
  return out;
}

std::optional<std::pair<BuildingVersion, std::string>> Storage::ActiveBuilding(std::string& error) {
  const std::lock_guard lock(mutex_);
  Statement active(db_,
                   "SELECT version, building_id, sha256, length(text), created_unix, active, "
                   "text FROM building_versions WHERE active = 1");
  if (!active.ok()) {
    error = sqlite3_errmsg(db_);
    return std::nullopt;
  }
  if (active.Step() != SQLITE_ROW) return std::nullopt;
  return std::make_pair(ReadVersion(active), active.Text(6));
}

std::optional<std::string> Storage::BuildingText(int64_t version, std::string& error) {
  const std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT text FROM building_versions WHERE version = ?");
  s.Bind(1, version);
  if (!s.ok() || s.Step() != SQLITE_ROW) {
    error = "no version " + std::to_string(version);
    return std::nullopt;
  }
  return s.Text(0);
}

bool Storage::RecordSession(const std::string& id, int64_t building_version,
                            const std::string& state, int64_t frames,
                            const std::vector<TrackPoint>& points, std::string& error) {
  const std::lock_guard lock(mutex_);
  if (!Exec("BEGIN IMMEDIATE", error)) return false;
  const int64_t now = NowUnix();
  Statement upsert(db_,
                   "INSERT INTO sessions (id, building_version, started_unix, updated_unix, "
                   "state, frames) VALUES (?1, ?2, ?3, ?3, ?4, ?5) ON CONFLICT(id) DO UPDATE "
                   "SET updated_unix = ?3, state = ?4, frames = ?5");
  upsert.Bind(1, id);
  upsert.Bind(2, building_version);
  upsert.Bind(3, now);
  upsert.Bind(4, state);
  upsert.Bind(5, frames);
  bool ok = upsert.ok() && upsert.Step() == SQLITE_DONE;
  Statement insert(db_,
                   "INSERT INTO trajectory_points (session, t, state, floor, x, y) "
                   "VALUES (?, ?, ?, ?, ?, ?)");
  for (size_t i = 0; ok && i < points.size(); ++i) {
    const TrackPoint& p = points[i];
    sqlite3_reset(insert.get());
    insert.Bind(1, id);
    sqlite3_bind_double(insert.get(), 2, p.t_s);
    insert.Bind(3, p.state);
    if (p.floor.empty()) {
      sqlite3_bind_null(insert.get(), 4);
      sqlite3_bind_null(insert.get(), 5);
      sqlite3_bind_null(insert.get(), 6);
    } else {
      insert.Bind(4, p.floor);
      sqlite3_bind_double(insert.get(), 5, p.x);
      sqlite3_bind_double(insert.get(), 6, p.y);
    }
    ok = insert.ok() && insert.Step() == SQLITE_DONE;
  }
  if (!ok) return Rollback(error);
  return Exec("COMMIT", error);
}

bool Storage::AddSemanticPoints(int64_t building_version, const std::vector<StoredPoint>& points,
                                std::string& error) {
  const std::lock_guard lock(mutex_);
  if (!Exec("BEGIN IMMEDIATE", error)) return false;
  Statement insert(db_,
                   "INSERT INTO semantic_points (building_version, floor, x, y, z, seen_x, "
                   "seen_y, seen_z) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  bool ok = insert.ok();
  for (size_t i = 0; ok && i < points.size(); ++i) {
    const StoredPoint& p = points[i];
    sqlite3_reset(insert.get());
    insert.Bind(1, building_version);
    insert.Bind(2, p.floor);
    for (int k = 0; k < 3; ++k) {
      sqlite3_bind_double(insert.get(), 3 + k, p.position[static_cast<size_t>(k)]);
      sqlite3_bind_double(insert.get(), 6 + k, p.seen_from[static_cast<size_t>(k)]);
    }
    ok = insert.Step() == SQLITE_DONE;
  }
  if (!ok) return Rollback(error);
  return Exec("COMMIT", error);
}

std::vector<StoredPoint> Storage::SemanticPoints(int64_t building_version, size_t max_points,
                                                 std::string& error) {
  const std::lock_guard lock(mutex_);
  Statement q(db_,
              "SELECT floor, x, y, z, seen_x, seen_y, seen_z FROM semantic_points WHERE "
              "building_version = ? ORDER BY rowid LIMIT ?");
  q.Bind(1, building_version);
  q.Bind(2, static_cast<int64_t>(max_points));
  std::vector<StoredPoint> out;
  int rc = SQLITE_ROW;
  while (q.ok() && (rc = q.Step()) == SQLITE_ROW) {
    StoredPoint p;
    p.floor = q.Text(0);
    for (int k = 0; k < 3; ++k) {
      p.position[static_cast<size_t>(k)] = sqlite3_column_double(q.get(), 1 + k);
      p.seen_from[static_cast<size_t>(k)] = sqlite3_column_double(q.get(), 4 + k);
    }
    out.push_back(std::move(p));
  }
  if (!q.ok() || rc != SQLITE_DONE) error = sqlite3_errmsg(db_);
  return out;
}

int64_t Storage::ExpireSessions(int64_t before_unix, std::string& error) {
  const std::lock_guard lock(mutex_);
  Statement del(db_, "DELETE FROM sessions WHERE updated_unix < ?");
  del.Bind(1, before_unix);
  if (!del.ok() || del.Step() != SQLITE_DONE) {
    error = sqlite3_errmsg(db_);
    return 0;
  }
  return sqlite3_changes(db_);
}

int64_t Storage::SessionCount(std::string& error) {
  const std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT count(*) FROM sessions");
  if (!s.ok() || s.Step() != SQLITE_ROW) {
    error = sqlite3_errmsg(db_);
    return 0;
  }
  return s.Int(0);
}

StorageWriter::StorageWriter(std::shared_ptr<Storage> storage, size_t max_pending)
    : storage_(std::move(storage)), max_pending_(max_pending) {
  thread_ = std::thread([this] {
    for (;;) {
      std::function<void(Storage&)> write;
      {
        std::unique_lock lock(mutex_);
        cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping, and everything written
        write = std::move(queue_.front());
        queue_.pop_front();
      }
      write(*storage_);
    }
  });
}

StorageWriter::~StorageWriter() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void StorageWriter::Post(std::function<void(Storage&)> write) {
  {
    const std::lock_guard lock(mutex_);
    if (queue_.size() >= max_pending_) {
      ++dropped_;
      return;
    }
    queue_.push_back(std::move(write));
  }
  cv_.notify_one();
}

int64_t StorageWriter::dropped() const {
  const std::lock_guard lock(mutex_);
  return dropped_;
}

}  // namespace camnav::server
