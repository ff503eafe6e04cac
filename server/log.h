// Structured logs: one JSON object per line on stdout ({"ts", "level", "msg", ...fields}).
#pragma once

#include <string_view>

#include <nlohmann/json_fwd.hpp>

namespace camnav::server {

enum class LogLevel { kDebug, kInfo, kWarn, kError };

// Thread-safe; `fields` must be a JSON object (or null).
void Log(LogLevel level, std::string_view message, const nlohmann::json& fields);
void Log(LogLevel level, std::string_view message);

}  // namespace camnav::server
