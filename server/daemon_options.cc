#include "server/daemon_options.h"

#include <charconv>

namespace camnav::server {

std::optional<HostPort> ParseListen(const std::string& listen) {
  HostPort out;
  std::string port;
  if (!listen.empty() && listen.front() == '[') {
    const size_t close = listen.find(']');
    if (close == std::string::npos || close + 1 >= listen.size() || listen[close + 1] != ':') {
      return std::nullopt;
    }
    out.host = listen.substr(1, close - 1);
    port = listen.substr(close + 2);
  } else if (const size_t colon = listen.rfind(':'); colon != std::string::npos) {
    out.host = listen.substr(0, colon);
    port = listen.substr(colon + 1);
  } else {
    port = listen;
  }
  if (out.host.empty()) out.host = "0.0.0.0";
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (ec != std::errc() || end != port.data() + port.size() || port.empty() || value > 65535) {
    return std::nullopt;
  }
  out.port = static_cast<uint16_t>(value);
  return out;
}

std::optional<std::string> DaemonOptions::Check() const {
  if (building_path.empty() && data_dir.empty()) return "--building (or --data) is required";
  if (!ParseListen(listen)) return "--listen must be host:port, e.g. 127.0.0.1:8080";
  if (io_threads < 1 || io_threads > 64) return "io_threads must be in [1, 64]";
  if (vision_threads < 1 || vision_threads > 64) return "vision_threads must be in [1, 64]";
  if (trajectory_hours < 1 || trajectory_hours > 24 * 365) {
    return "trajectory_hours must be in [1, 8760]";
  }
  if (max_request_body_bytes < 1024) return "max_request_body_bytes must be >= 1024";
  if (request_timeout.count() < 1) return "request_timeout must be >= 1 s";
  return std::nullopt;
}

}  // namespace camnav::server
