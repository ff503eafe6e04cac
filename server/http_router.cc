#include "server/http_router.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <boost/beast/http/field.hpp>
#include <boost/beast/http/verb.hpp>
#include <nlohmann/json.hpp>

#include "config/building_json.h"

namespace camnav::server {
namespace {

namespace http = boost::beast::http;
namespace fs = std::filesystem;
using nlohmann::json;

constexpr size_t kMaxStaticFileBytes = size_t{32} << 20;

Response JsonResponse(const Request& request, http::status status, const json& body) {
  Response res{status, request.version()};
  res.set(http::field::content_type, "application/json");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(request.keep_alive());
  res.body() = body.dump() + "\n";
  res.prepare_payload();
  return res;
}

std::string MimeType(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".webmanifest") return "application/manifest+json";
  return "application/octet-stream";
}

std::optional<std::string> ReadSmallFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  const auto size = fs::file_size(path, ec);
  if (ec || size > kMaxStaticFileBytes) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  if (!in.good() && !in.eof()) return std::nullopt;
  return out.str();
}

Response FileResponse(const Request& request, const fs::path& path) {
  const auto body = ReadSmallFile(path);
  if (!body) {
    return ErrorResponse(request, http::status::not_found, "NOT_FOUND", "no such file");
  }
  Response res{http::status::ok, request.version()};
  res.set(http::field::content_type, MimeType(path));
  res.keep_alive(request.keep_alive());
  res.body() = *body;
  res.prepare_payload();
  return res;
}

// Maps a URL path to a file below `root`; empty for anything that could leave it.
std::optional<fs::path> StaticPath(const std::string& root, std::string_view target) {
  if (root.empty()) return std::nullopt;
  std::string path(target.substr(0, target.find_first_of("?#")));
  if (path.empty() || path.front() != '/') return std::nullopt;
  if (path.find("..") != std::string::npos || path.find('\\') != std::string::npos ||
      path.find('\0') != std::string::npos || path.find('%') != std::string::npos) {
    return std::nullopt;
  }
  if (path.back() == '/') path += "index.html";
  if (path == "/admin") path = "/admin/index.html";
  return fs::path(root) / path.substr(1);
}

Response FloorImage(const Request& request, const AppState& state, std::string_view floor_id) {
  const auto floor = state.building->FindFloor(floor_id);
  if (!floor) {
    return ErrorResponse(request, http::status::not_found, "UNKNOWN_FLOOR",
                         "no floor \"" + std::string(floor_id) + "\"");
  }
  const auto& image = state.building->floors()[*floor].image;
  if (!image) {
    return ErrorResponse(request, http::status::not_found, "NO_FLOOR_IMAGE",
                         "floor \"" + std::string(floor_id) + "\" has no image");
  }
  return FileResponse(request, image->path);
}

}  // namespace

Response ErrorResponse(const Request& request, http::status status, const std::string& code,
                       const std::string& message) {
  return JsonResponse(request, status, {{"error", {{"code", code}, {"message", message}}}});
}

Response HandleRequest(const Request& request, const AppState& state) {
  const std::string_view target = request.target();
  const std::string_view path = target.substr(0, target.find('?'));
  const bool read_only =
      request.method() == http::verb::get || request.method() == http::verb::head;

  if (path == "/livez") {
    return JsonResponse(request, http::status::ok, {{"status", "ok"}});
  }
  if (path == "/readyz") {
    const bool ready = state.building != nullptr;
    return JsonResponse(
        request, ready ? http::status::ok : http::status::service_unavailable,
        {{"ready", ready}, {"building", ready ? state.building->id() : std::string()}});
  }
  if (path.rfind("/api/", 0) == 0) {
    if (!read_only) {
      return ErrorResponse(
          request, http::status::method_not_allowed, "METHOD_NOT_ALLOWED",
          std::string(request.method_string()) + " is not allowed on " + std::string(path));
    }
    if (state.building == nullptr) {
      return ErrorResponse(request, http::status::service_unavailable, "NOT_READY",
                           "no building is loaded");
    }
    if (path == "/api/v1/building") {
      return JsonResponse(request, http::status::ok, config::PublicBuildingJson(*state.building));
    }
    constexpr std::string_view kFloors = "/api/v1/floors/";
    constexpr std::string_view kImage = "/image";
    if (path.rfind(kFloors, 0) == 0 && path.size() > kFloors.size() + kImage.size() &&
        path.substr(path.size() - kImage.size()) == kImage) {
      return FloorImage(request, state,
                        path.substr(kFloors.size(), path.size() - kFloors.size() - kImage.size()));
    }
    return ErrorResponse(request, http::status::not_found, "NOT_FOUND",
                         "no API route " + std::string(path));
  }
  if (!read_only) {
    return ErrorResponse(request, http::status::method_not_allowed, "METHOD_NOT_ALLOWED",
                         "only GET and HEAD are allowed here");
  }
  const auto file = StaticPath(state.web_root, target);
  if (!file) {
    return ErrorResponse(request, http::status::bad_request, "BAD_PATH", "invalid path");
  }
  return FileResponse(request, *file);
}

}  // namespace camnav::server
