// A phone client's WebSocket session (/api/v1/ws, docs/interfaces.md): hello, frames, updates.
// Messages are read and written on the connection's strand; each frame is decoded and processed
// by core/nav's Session on the vision pool, one at a time. Latest frame wins: a frame arriving
// while one is processed replaces any frame still waiting (the next update counts the drops).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>

#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/ssl/ssl_stream.hpp>

#include "core/nav/session.h"
#include "server/http_router.h"

namespace camnav::server {

using TlsStream = boost::beast::ssl_stream<boost::beast::tcp_stream>;

struct WsOptions {
  size_t max_message_bytes = size_t{4} << 20;  // larger: closed with 1009
  int64_t max_jpeg_pixels = int64_t{4096} * 3072;
  double max_frames_per_s = 30.0;   // more are dropped, with a RATE_LIMITED error each second
  double max_texts_per_s = 20.0;    // more are refused with RATE_LIMITED
  int max_consecutive_errors = 20;  // then the session is closed (1008)
  std::chrono::seconds handshake_timeout{10};
  std::chrono::seconds idle_timeout{60};  // pings are sent at half of it
  SessionOptions session;

  std::optional<std::string> Check() const;
};

// What the HTTP server tracks of an open connection, to close it on shutdown.
class Closable {
 public:
  virtual ~Closable() = default;
  // Closes once the work in progress is done (a WebSocket: with close code 1001 and a reason).
  virtual void Shutdown() = 0;
};

// Takes over `stream` (plain TCP, or TLS after its handshake) after the HTTP upgrade request
// `upgrade` to /api/v1/ws. `state` gives the served state for each frame: when its building
// changes, the session goes on with the new one (locating again, same destination). `on_end` runs
// when the session is gone.
std::shared_ptr<Closable> StartWebSocketSession(
    boost::beast::tcp_stream stream, Request upgrade,
    std::function<std::shared_ptr<const AppState>()> state, boost::asio::thread_pool& vision,
    const WsOptions& options, std::function<void()> on_end);
std::shared_ptr<Closable> StartWebSocketSession(
    TlsStream stream, Request upgrade, std::function<std::shared_ptr<const AppState>()> state,
    boost::asio::thread_pool& vision, const WsOptions& options, std::function<void()> on_end);

}  // namespace camnav::server
