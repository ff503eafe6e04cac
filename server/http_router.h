// The HTTP API as a pure function: request + an immutable state snapshot -> response.
// Testable without sockets (docs/interfaces.md lists the routes).
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>

#include "core/building/building.h"

namespace camnav::server {

using Request = boost::beast::http::request<boost::beast::http::string_body>;
using Response = boost::beast::http::response<boost::beast::http::string_body>;

// What a request may read; replaced as a whole (never mutated) when the building changes.
struct AppState {
  std::shared_ptr<const Building> building;
  std::string web_root;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
};

Response HandleRequest(const Request& request, const AppState& state);

// A JSON error body {"error": {"code", "message"}} with the given status.
Response ErrorResponse(const Request& request, boost::beast::http::status status,
                       const std::string& code, const std::string& message);

}  // namespace camnav::server
