#include "server/session_registry.h"

#include <random>

namespace camnav::server {

void SessionRegistry::Put(const SessionSummary& summary) {
  const std::lock_guard lock(mutex_);
  sessions_[summary.id] = summary;
}

void SessionRegistry::Remove(const std::string& id) {
  const std::lock_guard lock(mutex_);
  sessions_.erase(id);
}

std::vector<SessionSummary> SessionRegistry::List() const {
  const std::lock_guard lock(mutex_);
  std::vector<SessionSummary> out;
  for (const auto& [id, s] : sessions_) out.push_back(s);
  return out;
}

size_t SessionRegistry::size() const {
  const std::lock_guard lock(mutex_);
  return sessions_.size();
}

std::string NewSessionId() {
  thread_local std::mt19937_64 rng(std::random_device{}());
  static const char* kHex = "0123456789abcdef";
  std::string id;
  for (int i = 0; i < 2; ++i) {
    uint64_t v = rng();
    for (int k = 0; k < 16; ++k, v >>= 4) id += kHex[v & 15];
  }
  return id;
}

}  // namespace camnav::server
