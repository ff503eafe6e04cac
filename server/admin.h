// The admin routes' logic: bearer-token checks (the token stored hashed, compared in constant
// time, failures rate-limited) and the building versions (PUT validates with the loader,
// stores a version and switches to it; rollback). Thread-safe.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <nlohmann/json_fwd.hpp>

#include "core/building/building.h"

namespace camnav::server {

class Storage;

struct AdminOptions {
  std::optional<std::array<uint8_t, 32>> token_sha256;  // none: admin routes always refuse
  int max_failures = 10;                                // per window, from all clients
  std::chrono::seconds failure_window{60};
  std::string base_dir = ".";  // relative paths in uploaded building files
};

class Admin {
 public:
  // Switches the daemon to a building (the version it was stored as).
  using Switch = std::function<void(std::shared_ptr<const Building>, int64_t version)>;

  Admin(std::shared_ptr<Storage> storage, AdminOptions options, Switch on_switch);

  enum class Auth { kOk, kMissing, kWrong, kLimited };
  // `authorization` is the request's Authorization header (empty when absent).
  Auth Authorize(std::string_view authorization);

  // (HTTP status, JSON body)
  std::pair<int, nlohmann::json> PutBuilding(const std::string& text);
  std::pair<int, nlohmann::json> Versions();
  std::pair<int, nlohmann::json> Rollback(const std::string& body);

 private:
  std::pair<int, nlohmann::json> Load(const std::string& text,
                                      std::shared_ptr<const Building>& out);

  std::shared_ptr<Storage> storage_;
  AdminOptions options_;
  Switch on_switch_;
  std::mutex mutex_;  // failures_, and one building change at a time
  std::deque<std::chrono::steady_clock::time_point> failures_;
};

// The token in a token file: its first line, without surrounding white space; empty when the
// file cannot be read or holds no token.
std::string ReadTokenFile(const std::string& path, std::string& error);

}  // namespace camnav::server
