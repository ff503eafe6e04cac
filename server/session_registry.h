// The daemon's open WebSocket sessions, for GET /api/v1/sessions: a summary per session,
// updated by the session after each frame.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace camnav::server {

struct SessionSummary {
  std::string id;
  std::string state = "locating";
  std::string area;         // empty when unknown
  std::string destination;  // landmark id, empty when none
  int64_t frames = 0;
  int64_t dropped = 0;
  std::chrono::system_clock::time_point started = std::chrono::system_clock::now();
};

class SessionRegistry {
 public:
  void Put(const SessionSummary& summary);
  void Remove(const std::string& id);
  std::vector<SessionSummary> List() const;
  size_t size() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, SessionSummary> sessions_;
};

// A random session id (128 bits, hex).
std::string NewSessionId();

}  // namespace camnav::server
