#include "server/http_router.h"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <boost/beast/http/field.hpp>
#include <boost/beast/http/verb.hpp>
#include <nlohmann/json.hpp>

#include "config/building_json.h"
#include "config/nav_json.h"
#include "core/geometry/calibration.h"
#include "core/locate/locate.h"
#include "core/route/route.h"
#include "media/camera_source.h"
#include "server/admin.h"
#include "server/camera_ingest.h"
#include "server/demo_walks.h"
#include "server/metrics.h"
#include "server/multipart.h"
#include "server/openapi.h"
#include "server/semantic_store.h"
#include "server/session_registry.h"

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

// GET /api/v1/semantic-map?floor=&area=: the building version's labelled points and counts.
Response SemanticMapResponse(const Request& request, const AppState& state) {
  const std::string_view target = request.target();
  std::optional<size_t> floor, area;
  if (const auto f = QueryParam(target, "floor"); f && !f->empty()) {
    floor = state.building->FindFloor(*f);
    if (!floor) {
      return ErrorResponse(request, http::status::not_found, "UNKNOWN_FLOOR",
                           "no floor \"" + *f + "\"");
    }
  }
  if (const auto a = QueryParam(target, "area"); a && !a->empty()) {
    area = state.building->FindArea(*a);
    if (!area) {
      return ErrorResponse(request, http::status::not_found, "UNKNOWN_AREA",
                           "no area \"" + *a + "\"");
    }
  }
  constexpr size_t kMaxPoints = 20000;
  if (state.semantic) {
    return JsonResponse(request, http::status::ok, state.semantic->Json(floor, area, kMaxPoints));
  }
  const SemanticMap none(*state.building);
  return JsonResponse(request, http::status::ok,
                      config::SemanticMapJson(*state.building, none, floor, area, kMaxPoints));
}

// GET /api/v1/demo/walks and /api/v1/demo/walks/ID/frames/N (a JPEG).
Response DemoResponse(const Request& request, const AppState& state, std::string_view path) {
  constexpr std::string_view kWalks = "/api/v1/demo/walks";
  if (!state.demo && path == kWalks) {  // none to offer: an empty list, not an error
    return JsonResponse(request, http::status::ok,
                        {{"building", state.building->id()}, {"walks", json::array()}});
  }
  if (!state.demo) {
    return ErrorResponse(request, http::status::not_found, "NO_DEMO",
                         "this camnavd serves no demo walks (--demo-walks)");
  }
  if (path == kWalks) return JsonResponse(request, http::status::ok, DemoWalksJson(*state.demo));
  std::string_view rest = path.substr(std::min(path.size(), kWalks.size() + 1));
  const size_t slash = rest.find('/');
  constexpr std::string_view kFrames = "/frames/";
  if (path.rfind(std::string(kWalks) + "/", 0) != 0 || slash == std::string_view::npos ||
      rest.substr(slash, kFrames.size()) != kFrames) {
    return ErrorResponse(request, http::status::not_found, "NOT_FOUND",
                         "no API route " + std::string(path));
  }
  const DemoWalk* walk = state.demo->Find(rest.substr(0, slash));
  if (!walk) {
    return ErrorResponse(request, http::status::not_found, "UNKNOWN_WALK",
                         "no demo walk \"" + std::string(rest.substr(0, slash)) + "\"");
  }
  const std::string_view number = rest.substr(slash + kFrames.size());
  int index = -1;
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), index);
  if (ec != std::errc() || end != number.data() + number.size() || number.empty() || index < 0 ||
      index >= walk->count) {
    return ErrorResponse(
        request, http::status::not_found, "UNKNOWN_FRAME",
        "walk \"" + walk->id + "\" has frames 0.." + std::to_string(walk->count - 1));
  }
  Response res = FileResponse(request, state.demo->FramePath(*walk, index));
  if (res.result() == http::status::ok) res.set(http::field::content_type, "image/jpeg");
  return res;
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

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

json CamerasJson(const AppState& state) {
  json out = json::array();
  if (!state.cameras) return out;
  const auto statuses = state.cameras->Status();
  for (size_t c = 0; c < statuses.size(); ++c) {
    const CameraStatus& st = statuses[c];
    const Camera& cam = state.building->cameras()[c];
    out.push_back({{"id", st.id},
                   {"name", cam.name},
                   {"floor", state.building->floors()[cam.floor].id},
                   {"health", CameraHealthName(st.health)},
                   {"fps", st.fps},
                   {"configured_fps", cam.fps},
                   {"last_frame_age_s", st.last_frame_age_s ? json(*st.last_frame_age_s) : json()},
                   {"frames", st.frames},
                   {"reconnects", st.reconnects},
                   {"read_errors", st.read_errors},
                   {"last_error", st.last_error}});
  }
  return out;
}

// Named landmarks whose id, name or area name contains `q` (case-insensitive), or that the
// typo-tolerant search finds; all of them for an empty query.
json DestinationsJson(const Building& b, const std::string& q) {
  const std::string needle = Lower(q);
  std::optional<size_t> found;
  if (!q.empty()) found = FindDestination(b, q).landmark;
  json out = json::array();
  for (size_t i = 0; i < b.landmarks().size(); ++i) {
    const Landmark& l = b.landmarks()[i];
    if (l.name.empty()) continue;
    const std::string area = l.area ? b.areas()[*l.area].name : "";
    const bool match = needle.empty() || Lower(l.name).find(needle) != std::string::npos ||
                       Lower(l.id).find(needle) != std::string::npos ||
                       Lower(area).find(needle) != std::string::npos || found == i;
    if (!match) continue;
    out.push_back({{"id", l.id},
                   {"name", l.name},
                   {"kind", l.kind},
                   {"floor", b.floors()[l.floor].id},
                   {"position", {l.position.x(), l.position.y()}},
                   {"area", l.area ? json(b.areas()[*l.area].id) : json()},
                   {"area_name", l.area ? json(area) : json()}});
  }
  return out;
}

Response RouteResponse(const Request& request, const AppState& state) {
  const Building& b = *state.building;
  const auto from = QueryParam(request.target(), "from");
  const auto to = QueryParam(request.target(), "to");
  if (!from || !to || from->empty() || to->empty()) {
    return ErrorResponse(request, http::status::bad_request, "BAD_QUERY",
                         "route needs ?from=PLACE&to=PLACE");
  }
  size_t ends[2] = {0, 0};
  const std::string* names[2] = {&*from, &*to};
  for (int i = 0; i < 2; ++i) {
    const Destination d = FindDestination(b, *names[i]);
    if (!d.landmark) {
      json body = {{"error",
                    {{"code", "UNKNOWN_PLACE"},
                     {"message", UnknownPlaceMessage(*names[i], d)},
                     {"suggestions", d.suggestions}}}};
      return JsonResponse(request, http::status::not_found, body);
    }
    ends[i] = *d.landmark;
  }
  RouteOptions options;
  const auto accessible = QueryParam(request.target(), "accessible");
  options.accessible = accessible && (*accessible == "1" || *accessible == "true");
  const RouteGraph local(b);
  const RouteGraph& graph = state.graph ? *state.graph : local;
  const Route r = ShortestRoute(b, graph, ends[0], ends[1], options);
  if (!r.ok) {
    return ErrorResponse(request, http::status::unprocessable_entity, r.failure, r.message);
  }
  return JsonResponse(request, http::status::ok, config::RouteJson(b, r));
}

json SessionsJson(const AppState& state) {
  json out = json::array();
  if (!state.sessions) return out;
  for (const SessionSummary& s : state.sessions->List()) {
    const auto age = std::chrono::duration<double>(std::chrono::system_clock::now() - s.started);
    out.push_back({{"id", s.id},
                   {"state", s.state},
                   {"area", s.area.empty() ? json() : json(s.area)},
                   {"destination", s.destination.empty() ? json() : json(s.destination)},
                   {"frames", s.frames},
                   {"dropped", s.dropped},
                   {"age_s", age.count()}});
  }
  return out;
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::optional<std::string> PercentDecode(std::string_view s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') {
      out += ' ';
    } else if (s[i] == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int hi = HexValue(s[i + 1]), lo = HexValue(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      const char c = static_cast<char>(hi * 16 + lo);
      if (c == '\0') return std::nullopt;
      out += c;
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

constexpr int64_t kMaxLocatePixels = int64_t{4096} * 3072;

// POST /api/v1/locate: one phone JPEG against the cameras' live frames.
// POST /api/v1/calibrate: photos of a chessboard (multipart/form-data: "image" parts, and an
// optional "pattern" part {"columns", "rows", "square_mm"}) -> the camera's intrinsics.
Response CalibrateResponse(const Request& request) {
  const auto bad = [&](const std::string& code, const std::string& message) {
    return ErrorResponse(request, http::status::bad_request, code, message);
  };
  auto parsed = ParseMultipart(request[http::field::content_type], request.body());
  if (auto* why = std::get_if<std::string>(&parsed)) {
    return bad("BAD_FORM", "send the photos as multipart/form-data: " + *why);
  }
  ChessboardPattern pattern;
  std::vector<cv::Mat> photos;
  for (const FormPart& part : std::get<std::vector<FormPart>>(parsed)) {
    if (part.name == "pattern") {
      const json p = json::parse(part.body, nullptr, false);
      if (!p.is_object() || !p.value("columns", json()).is_number_integer() ||
          !p.value("rows", json()).is_number_integer() ||
          !p.value("square_mm", json()).is_number()) {
        return bad("BAD_PATTERN",
                   "pattern must be {\"columns\", \"rows\" (inner corners), "
                   "\"square_mm\"}");
      }
      pattern.columns = p["columns"].get<int>();
      pattern.rows = p["rows"].get<int>();
      pattern.square_m = p["square_mm"].get<double>() / 1000.0;
      if (auto why = pattern.Check()) return bad("BAD_PATTERN", *why);
    } else if (part.name == "image") {
      cv::Mat photo;
      if (const auto why = media::DecodeJpeg(part.body, photo, kMaxLocatePixels)) {
        return bad("BAD_IMAGE", "photo " + std::to_string(photos.size() + 1) + ": " + *why);
      }
      photos.push_back(std::move(photo));
    }
  }
  const CalibrationResult r = CalibrateChessboard(photos, pattern);
  if (!r.ok) {
    return JsonResponse(request,
                        r.failure == "BAD_INPUT" || r.failure == "SIZE_MISMATCH"
                            ? http::status::bad_request
                            : http::status::unprocessable_entity,
                        {{"ok", false},
                         {"error", {{"code", r.failure}, {"message", r.message}}},
                         {"rejected", r.rejected}});
  }
  return JsonResponse(request, http::status::ok,
                      {{"ok", true},
                       {"intrinsics", config::IntrinsicsJson(r.intrinsics)},
                       {"rms_px", r.rms_px},
                       {"views", r.views},
                       {"rejected", r.rejected}});
}

Response LocateResponse(const Request& request, const AppState& state) {
  const auto bad = [&](const std::string& code, const std::string& message) {
    return ErrorResponse(request, http::status::bad_request, code, message);
  };
  // The JPEG, intrinsics and gravity: the body and two headers, or the parts "image",
  // "intrinsics" and "gravity" of a multipart/form-data body.
  std::string_view jpeg = request.body();
  std::optional<std::string> intrinsics_text, gravity_text;
  const std::string_view content_type = request[http::field::content_type];
  const bool form = Lower(content_type).rfind("multipart/form-data", 0) == 0;
  std::vector<FormPart> parts;
  if (form) {
    auto parsed = ParseMultipart(content_type, request.body());
    if (auto* why = std::get_if<std::string>(&parsed)) return bad("BAD_FORM", *why);
    parts = std::move(std::get<std::vector<FormPart>>(parsed));
    const auto part = [&](std::string_view name) -> const FormPart* {
      for (const FormPart& p : parts) {
        if (p.name == name) return &p;
      }
      return nullptr;
    };
    const FormPart* image_part = part("image");
    if (!image_part) return bad("BAD_FORM", "the form has no \"image\" part (the phone's JPEG)");
    jpeg = image_part->body;
    if (const FormPart* k = part("intrinsics")) intrinsics_text = std::string(k->body);
    if (const FormPart* g = part("gravity")) gravity_text = std::string(g->body);
  } else {
    if (const auto h = request.find("X-Camnav-Intrinsics"); h != request.end()) {
      intrinsics_text = std::string(h->value());
    }
    if (const auto g = request.find("X-Camnav-Gravity"); g != request.end()) {
      gravity_text = std::string(g->value());
    }
  }
  const std::string k_where = form ? "the intrinsics part" : "X-Camnav-Intrinsics";
  const std::string g_where = form ? "the gravity part" : "X-Camnav-Gravity";
  if (!intrinsics_text) {
    return bad("BAD_INTRINSICS", form ? "the form has no \"intrinsics\" part"
                                      : "the X-Camnav-Intrinsics header must give the phone's "
                                        "intrinsics (or send a multipart/form-data body)");
  }
  const json k_json = json::parse(*intrinsics_text, nullptr, false);
  std::vector<config::Problem> problems;
  const auto k =
      k_json.is_discarded() ? std::nullopt : config::IntrinsicsFromJson(k_json, "", problems);
  if (!k) {
    return bad("BAD_INTRINSICS", k_json.is_discarded() ? k_where + " is not JSON"
                                 : problems.empty()    ? "invalid intrinsics"
                                                       : k_where + ": " + problems[0].ToString());
  }
  std::optional<Eigen::Vector3d> gravity;
  if (gravity_text) {
    const json gj = json::parse(*gravity_text, nullptr, false);
    if (gj.is_discarded() || !gj.is_array() || gj.size() != 3 || !gj[0].is_number() ||
        !gj[1].is_number() || !gj[2].is_number()) {
      return bad("BAD_GRAVITY", g_where + " must be a JSON array of three numbers");
    }
    gravity = Eigen::Vector3d(gj[0].get<double>(), gj[1].get<double>(), gj[2].get<double>());
    if (const auto why = CheckGravity(gravity)) return bad("BAD_GRAVITY", *why);
  }
  LocateMethod method = LocateMethod::kAuto;
  if (const auto m = QueryParam(request.target(), "method")) {
    const auto parsed = ParseLocateMethod(*m);
    if (!parsed) return bad("BAD_QUERY", "method must be anchor, isat or auto");
    method = *parsed;
  }
  cv::Mat image;
  if (const auto why = media::DecodeJpeg(jpeg, image, kMaxLocatePixels)) {
    return bad("BAD_IMAGE", std::string(form ? "the image part" : "the body") +
                                " must be the phone's JPEG: " + *why);
  }
  if (image.cols != k->width || image.rows != k->height) {
    return bad("SIZE_MISMATCH", "the JPEG is " + std::to_string(image.cols) + "x" +
                                    std::to_string(image.rows) + ", the intrinsics say " +
                                    std::to_string(k->width) + "x" + std::to_string(k->height));
  }
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::shared_ptr<const CameraFrameFeatures>> cameras;
  if (state.cameras) cameras = state.cameras->Prepared();
  FrameRefs refs;
  for (const auto& c : cameras) refs.push_back(c.get());
  const LocateOptions defaults;
  const PhoneFix located = LocatePhoneImage(*state.building, image, *k, refs, gravity, method,
                                            state.locate ? *state.locate : defaults);
  const Fix& fix = located.fix;
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (state.metrics) state.metrics->locate_latency.Observe(ms);
  if (!fix.ok) {
    const auto status =
        fix.failure == "BAD_INPUT" ? http::status::bad_request : http::status::unprocessable_entity;
    json body = {{"ok", false}, {"error", config::FixErrorJson(fix)}};
    if (refs.empty() && fix.failure == "NO_POI_MATCH") {
      body["error"]["message"] = "no camera has a current frame";
    }
    return JsonResponse(request, status, body);
  }
  json out = config::FixJson(*state.building, fix);
  out["stages_ms"]["features"] = located.features_ms;
  out["elapsed_ms"] = ms;
  return JsonResponse(request, http::status::ok, out);
}

// The admin routes (bearer token): PUT building, GET building/versions, POST building/rollback.
// GET /api/v1/cameras/ID/snapshot (admin): the camera's latest frame, a JPEG thumbnail.
Response SnapshotResponse(const Request& request, const AppState& state, std::string_view id) {
  const auto camera = state.building ? state.building->FindCamera(id) : std::nullopt;
  if (!camera) {
    return ErrorResponse(request, http::status::not_found, "UNKNOWN_CAMERA",
                         "no camera \"" + std::string(id) + "\"");
  }
  const std::string jpeg = state.cameras ? state.cameras->Thumbnail(*camera) : std::string();
  if (jpeg.empty()) {
    return ErrorResponse(request, http::status::service_unavailable, "NO_FRAME",
                         "camera \"" + std::string(id) + "\" has no frame yet");
  }
  Response res{http::status::ok, request.version()};
  res.set(http::field::content_type, "image/jpeg");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(request.keep_alive());
  res.body() = jpeg;
  res.prepare_payload();
  return res;
}

std::optional<Response> AdminResponse(const Request& request, const AppState& state,
                                      std::string_view path) {
  const auto method = request.method();
  const bool put_building = method == http::verb::put && path == "/api/v1/building";
  const bool versions = method == http::verb::get && path == "/api/v1/building/versions";
  const bool rollback = method == http::verb::post && path == "/api/v1/building/rollback";
  constexpr std::string_view kCameras = "/api/v1/cameras/";
  constexpr std::string_view kSnapshot = "/snapshot";
  const bool snapshot = method == http::verb::get && path.rfind(kCameras, 0) == 0 &&
                        path.size() > kCameras.size() + kSnapshot.size() &&
                        path.substr(path.size() - kSnapshot.size()) == kSnapshot;
  if (!put_building && !versions && !rollback && !snapshot) return std::nullopt;
  const auto header = request.find(http::field::authorization);
  const std::string_view authorization =
      header == request.end() ? std::string_view() : std::string_view(header->value());
  const Admin::Auth auth =
      state.admin ? state.admin->Authorize(authorization) : Admin::Auth::kMissing;
  if (auth == Admin::Auth::kLimited) {
    return ErrorResponse(request, http::status::too_many_requests, "TOO_MANY_ATTEMPTS",
                         "too many failed admin logins; wait a minute");
  }
  if (auth != Admin::Auth::kOk) {
    Response res = ErrorResponse(
        request, http::status::unauthorized, "UNAUTHORIZED",
        !state.admin ? "admin routes are off: start camnavd with --admin-token-file"
        : auth == Admin::Auth::kMissing ? "admin routes need Authorization: Bearer TOKEN"
                                        : "the admin token is wrong");
    res.set(http::field::www_authenticate, "Bearer");
    return res;
  }
  if (snapshot) {
    return SnapshotResponse(
        request, state,
        path.substr(kCameras.size(), path.size() - kCameras.size() - kSnapshot.size()));
  }
  const auto [status, body] = put_building ? state.admin->PutBuilding(request.body())
                              : versions   ? state.admin->Versions()
                                           : state.admin->Rollback(request.body());
  return JsonResponse(request, static_cast<http::status>(status), body);
}

}  // namespace

bool IsVisionRequest(const Request& request) {
  const std::string_view target = request.target();
  const std::string_view path = target.substr(0, target.find('?'));
  return request.method() == http::verb::post &&
         (path == "/api/v1/locate" || path == "/api/v1/calibrate");
}

Response HandleVisionRequest(const Request& request, const AppState& state) {
  if (state.building == nullptr) {
    return ErrorResponse(request, http::status::service_unavailable, "NOT_READY",
                         "no building is loaded");
  }
  const std::string_view target = request.target();
  if (target.substr(0, target.find('?')) == "/api/v1/calibrate") return CalibrateResponse(request);
  return LocateResponse(request, state);
}

std::optional<std::string> QueryParam(std::string_view target, std::string_view name) {
  const size_t q = target.find('?');
  if (q == std::string_view::npos) return std::nullopt;
  std::string_view rest = target.substr(q + 1);
  rest = rest.substr(0, rest.find('#'));
  while (!rest.empty()) {
    const size_t amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    const size_t eq = pair.find('=');
    const std::string_view key = pair.substr(0, eq);
    if (key == name) {
      return PercentDecode(eq == std::string_view::npos ? std::string_view() : pair.substr(eq + 1));
    }
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return std::nullopt;
}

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
  if (state.metrics) state.metrics->http_requests.fetch_add(1, std::memory_order_relaxed);
  if (path == "/readyz") {
    const bool ready = state.building != nullptr;
    json body = {{"ready", ready}, {"building", ready ? state.building->id() : std::string()}};
    if (ready && state.cameras) {
      int online = 0;
      const auto statuses = state.cameras->Status();
      for (const CameraStatus& c : statuses) online += c.health == CameraHealth::kOnline;
      body["cameras"] = {{"total", statuses.size()}, {"online", online}};
    }
    return JsonResponse(request, ready ? http::status::ok : http::status::service_unavailable,
                        body);
  }
  if (path == "/openapi.json" && read_only) {
    Response res{http::status::ok, request.version()};
    res.set(http::field::content_type, "application/json");
    res.keep_alive(request.keep_alive());
    res.body() = std::string(OpenApiDocument());
    res.prepare_payload();
    return res;
  }
  if (path == "/metrics" && read_only) {
    Response res{http::status::ok, request.version()};
    res.set(http::field::content_type, "text/plain; version=0.0.4; charset=utf-8");
    res.keep_alive(request.keep_alive());
    const Metrics none;
    res.body() = (state.metrics ? *state.metrics : none)
                     .Render(state.cameras ? state.cameras->Status() : std::vector<CameraStatus>{});
    res.prepare_payload();
    return res;
  }
  if (path.rfind("/api/", 0) == 0) {
    if (auto admin = AdminResponse(request, state, path)) return std::move(*admin);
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
    if (path == "/api/v1/cameras") {
      return JsonResponse(request, http::status::ok, {{"cameras", CamerasJson(state)}});
    }
    if (path == "/api/v1/destinations") {
      const auto q = QueryParam(target, "q");
      if (target.find("q=") != std::string_view::npos && !q) {
        return ErrorResponse(request, http::status::bad_request, "BAD_QUERY",
                             "q is not validly percent-encoded");
      }
      return JsonResponse(request, http::status::ok,
                          {{"destinations", DestinationsJson(*state.building, q.value_or(""))}});
    }
    if (path == "/api/v1/route") return RouteResponse(request, state);
    if (path.rfind("/api/v1/demo/", 0) == 0) return DemoResponse(request, state, path);
    if (path == "/api/v1/semantic-map") return SemanticMapResponse(request, state);
    if (path == "/api/v1/sessions") {
      return JsonResponse(request, http::status::ok, {{"sessions", SessionsJson(state)}});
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
