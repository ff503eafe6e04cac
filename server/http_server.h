// The listening socket and HTTP connections of camnavd (Boost.Beast). Each connection runs on
// its own strand; requests are answered by HandleRequest against the current AppState.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "server/daemon_options.h"

namespace boost::asio {
class io_context;
class thread_pool;
}  // namespace boost::asio

namespace camnav::server {

struct AppState;
struct WsOptions;

class HttpServer {
 public:
  using StateProvider = std::function<std::shared_ptr<const AppState>()>;

  // WebSocket sessions run their vision work on `vision`.
  HttpServer(boost::asio::io_context& io, DaemonOptions options, StateProvider state,
             boost::asio::thread_pool& vision, const WsOptions& ws_options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts accepting; an error message when the address cannot be used.
  std::optional<std::string> Start();
  uint16_t port() const;

  // Stops accepting, lets in-flight requests finish and closes idle connections.
  void Stop();
  // Connections still open.
  size_t active_connections() const;

  struct Impl;  // the acceptor and the open connections, shared with them

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace camnav::server
