// camnavd's settings, from the command line or a daemon.json (docs/interfaces.md).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace camnav::server {

struct DaemonOptions {
  std::string building_path;
  std::string listen = "127.0.0.1:8080";  // host:port; port 0 picks a free one
  std::string web_root;                   // static files of the web client
  int io_threads = 2;
  int vision_threads = 2;
  std::string vocabulary_path;   // empty: the shipped vocabulary; "none": no camera selection
  std::string data_dir;          // empty: no storage (no building versions, no trajectories)
  int trajectory_hours = 24;     // session trajectories older than this are deleted
  std::string admin_token_file;  // empty: admin routes answer 401
  std::string demo_walks_dir;    // a camnav sim output whose walks the web client can play
  std::string tls_cert;          // PEM certificate chain; with tls_key: the port speaks TLS only
  std::string tls_key;           // PEM private key of tls_cert
  size_t max_request_body_bytes = size_t{8} << 20;
  std::chrono::seconds request_timeout{30};
  std::chrono::seconds shutdown_grace{4};

  std::optional<std::string> Check() const;
};

struct HostPort {
  std::string host;
  uint16_t port = 0;
};

// Reads a daemon.json (the command line's settings under the same names: building, listen,
// web_root, io_threads, vision_threads, vocabulary, data, admin_token_file, trajectory_hours,
// demo_walks, tls_cert, tls_key) into `options`; relative paths are relative to the file's folder.
// The problem, naming the key, when the file is not valid.
std::optional<std::string> LoadDaemonConfig(const std::string& path, DaemonOptions& options);

// "127.0.0.1:8080", "[::1]:8080", ":8080" (all interfaces) or "8080".
std::optional<HostPort> ParseListen(const std::string& listen);

}  // namespace camnav::server
