// The HTTP API as a pure function: request + an immutable state snapshot -> response.
// Testable without sockets (docs/interfaces.md lists the routes).
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>

#include "core/building/building.h"
#include "core/locate/fix.h"

namespace camnav {
class RouteGraph;
}

namespace camnav::server {

using Request = boost::beast::http::request<boost::beast::http::string_body>;
using Response = boost::beast::http::response<boost::beast::http::string_body>;

class Admin;
class StorageWriter;
class CameraSet;
struct DemoWalks;
class SemanticStore;
class SessionRegistry;
struct Metrics;

// What a request may read; replaced as a whole (never mutated) when the building changes. The
// camera set, registry and metrics are themselves thread-safe; any of them may be null (tests).
struct AppState {
  std::shared_ptr<const Building> building;
  std::shared_ptr<const camnav::RouteGraph> graph;  // the building's
  std::shared_ptr<CameraSet> cameras;
  std::shared_ptr<SessionRegistry> sessions;
  std::shared_ptr<Metrics> metrics;
  std::shared_ptr<Admin> admin;           // null: admin routes answer 401
  std::shared_ptr<StorageWriter> writer;  // null without --data: nothing is recorded
  // What the cameras' frames were prepared with; POST locate matches phone images with it.
  std::shared_ptr<const LocateOptions> locate;
  std::shared_ptr<const DemoWalks> demo;    // null without --demo-walks
  std::shared_ptr<SemanticStore> semantic;  // the building version's semantic map
  int64_t building_version = 0;             // the stored version served (0 without storage)
  std::string web_root;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
};

// The value of query parameter `name` in a request target, percent-decoded; empty optional
// when absent or badly encoded.
std::optional<std::string> QueryParam(std::string_view target, std::string_view name);

Response HandleRequest(const Request& request, const AppState& state);

// True for requests that do vision work (POST /api/v1/locate): the server runs them with
// HandleVisionRequest on its vision pool, never on an I/O thread.
bool IsVisionRequest(const Request& request);
Response HandleVisionRequest(const Request& request, const AppState& state);

// A JSON error body {"error": {"code", "message"}} with the given status.
Response ErrorResponse(const Request& request, boost::beast::http::status status,
                       const std::string& code, const std::string& message);

}  // namespace camnav::server
