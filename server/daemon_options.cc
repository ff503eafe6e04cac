#include "server/daemon_options.h"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace camnav::server {

std::optional<std::string> LoadDaemonConfig(const std::string& path, DaemonOptions& options) {
  std::ifstream in(path);
  if (!in) return "cannot read " + path;
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().size() > (size_t{1} << 20)) return path + ": larger than 1 MiB";
  const nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded()) return path + ": not JSON";
  if (!j.is_object()) return path + ": must be a JSON object";
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const auto file = [&](const nlohmann::json& v) {
    const std::filesystem::path p(v.get<std::string>());
    return (p.is_absolute() || v.get<std::string>().empty() ? p : dir / p).string();
  };
  for (const auto& [key, value] : j.items()) {
    const std::string where = path + ": /" + key;
    const bool is_path = key == "building" || key == "web_root" || key == "data" ||
                         key == "admin_token_file" || key == "vocabulary" || key == "demo_walks";
    if (is_path || key == "listen") {
      if (!value.is_string()) return where + " must be a string";
      if (key == "listen") options.listen = value.get<std::string>();
      if (key == "building") options.building_path = file(value);
      if (key == "web_root") options.web_root = file(value);
      if (key == "data") options.data_dir = file(value);
      if (key == "admin_token_file") options.admin_token_file = file(value);
      if (key == "demo_walks") options.demo_walks_dir = file(value);
      if (key == "tls_cert") options.tls_cert = file(value);
      if (key == "tls_key") options.tls_key = file(value);
      if (key == "vocabulary") {
        options.vocabulary_path = value == "none" ? std::string("none") : file(value);
      }
    } else if (key == "io_threads" || key == "vision_threads" || key == "trajectory_hours") {
      if (!value.is_number_integer()) return where + " must be an integer";
      const int v = value.get<int>();
      if (key == "io_threads") options.io_threads = v;
      if (key == "vision_threads") options.vision_threads = v;
      if (key == "trajectory_hours") options.trajectory_hours = v;
    } else {
      return where +
             ": unknown setting (building, listen, web_root, io_threads, vision_threads, "
             "vocabulary, data, admin_token_file, trajectory_hours, demo_walks, tls_cert, tls_key)";
    }
  }
  return std::nullopt;
}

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
  if (tls_cert.empty() != tls_key.empty()) return "--tls-cert and --tls-key go together";
  return std::nullopt;
}

}  // namespace camnav::server
