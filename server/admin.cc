#include "server/admin.h"

#include <fstream>

#include <nlohmann/json.hpp>

#include "config/building_json.h"
#include "config/building_loader.h"
#include "server/log.h"
#include "server/sha256.h"
#include "server/storage.h"

namespace camnav::server {

using nlohmann::json;

namespace {

json Error(const std::string& code, const std::string& message) {
  return {{"error", {{"code", code}, {"message", message}}}};
}

}  // namespace

Admin::Admin(std::shared_ptr<Storage> storage, AdminOptions options, Switch on_switch)
    : storage_(std::move(storage)),
      options_(std::move(options)),
      on_switch_(std::move(on_switch)) {}

Admin::Auth Admin::Authorize(std::string_view authorization) {
  const std::lock_guard lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  while (!failures_.empty() && now - failures_.front() > options_.failure_window) {
    failures_.pop_front();
  }
  if (static_cast<int>(failures_.size()) >= options_.max_failures) return Auth::kLimited;
  constexpr std::string_view kBearer = "Bearer ";
  if (authorization.size() <= kBearer.size() ||
      authorization.substr(0, kBearer.size()) != kBearer) {
    failures_.push_back(now);
    return Auth::kMissing;
  }
  const auto given = Sha256(authorization.substr(kBearer.size()));
  if (!options_.token_sha256 || !ConstantTimeEqual(given, *options_.token_sha256)) {
    failures_.push_back(now);
    return Auth::kWrong;
  }
  return Auth::kOk;
}

std::pair<int, json> Admin::Load(const std::string& text, std::shared_ptr<const Building>& out) {
  config::LoadOptions options;
  options.base_dir = options_.base_dir;
  const auto loaded = config::LoadBuildingText(text, options);
  if (!loaded.ok()) {
    json body = Error("INVALID_BUILDING",
                      std::to_string(loaded.errors.size()) + " problem(s) in the building file");
    body["error"]["problems"] = config::ProblemsJson(loaded.errors);
    return {422, body};
  }
  out = loaded.building;
  return {200, json::object()};
}

std::pair<int, json> Admin::PutBuilding(const std::string& text) {
  const std::lock_guard lock(mutex_);
  std::shared_ptr<const Building> building;
  auto result = Load(text, building);
  if (!building) return result;
  int64_t version = 0;
  if (storage_) {
    std::string error;
    const auto stored = storage_->AddBuildingVersion(building->id(), text, error);
    if (!stored) return {500, Error("STORAGE_FAILED", error)};
    version = *stored;
  }
  on_switch_(building, version);
  Log(LogLevel::kInfo, "building switched", {{"building", building->id()}, {"version", version}});
  return {200,
          {{"ok", true},
           {"building", building->id()},
           {"version", version},
           {"summary", config::SummaryJson(config::Summarize(*building))}}};
}

std::pair<int, json> Admin::Versions() {
  if (!storage_) return {409, Error("NO_STORAGE", "camnavd runs without --data: no versions")};
  std::string error;
  json versions = json::array();
  for (const BuildingVersion& v : storage_->BuildingVersions(error)) {
    versions.push_back({{"version", v.version},
                        {"building", v.building_id},
                        {"sha256", v.sha256},
                        {"size_bytes", v.size_bytes},
                        {"created_unix", v.created_unix},
                        {"active", v.active}});
  }
  if (!error.empty()) return {500, Error("STORAGE_FAILED", error)};
  return {200, {{"versions", versions}}};
}

std::pair<int, json> Admin::Rollback(const std::string& body) {
  if (!storage_) return {409, Error("NO_STORAGE", "camnavd runs without --data: no versions")};
  const json j = json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("version") ||
      !j["version"].is_number_integer()) {
    return {400, Error("BAD_REQUEST", "the body must be {\"version\": N}")};
  }
  const int64_t version = j["version"].get<int64_t>();
  const std::lock_guard lock(mutex_);
  std::string error;
  const auto text = storage_->BuildingText(version, error);
  if (!text) return {404, Error("UNKNOWN_VERSION", error)};
  std::shared_ptr<const Building> building;
  auto result = Load(*text, building);
  if (!building) return result;  // e.g. a floor image it names has gone
  if (!storage_->ActivateBuildingVersion(version, error)) {
    return {500, Error("STORAGE_FAILED", error)};
  }
  on_switch_(building, version);
  Log(LogLevel::kInfo, "building rolled back",
      {{"building", building->id()}, {"version", version}});
  return {200, {{"ok", true}, {"building", building->id()}, {"version", version}}};
}

std::string ReadTokenFile(const std::string& path, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot read " + path;
    return "";
  }
  std::string line;
  std::getline(in, line);
  const auto first = line.find_first_not_of(" \t\r\n");
  const auto last = line.find_last_not_of(" \t\r\n");
  if (first == std::string::npos) {
    error = path + " holds no token";
    return "";
  }
  std::string token = line.substr(first, last - first + 1);
  if (token.size() < 16) {
    error = path + ": the token must have at least 16 characters";
    return "";
  }
  return token;
}

}  // namespace camnav::server
