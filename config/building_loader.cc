#include "config/building_loader.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "config/building_json.h"
#include "config/json_reader.h"
#include "core/building/graph.h"
#include "core/geometry/polygon.h"
#include "core/geometry/rigid3.h"

namespace camnav::config {
namespace {

namespace fs = std::filesystem;

// A JsonReader that also knows the load options (base folder, environment, file checks).
class Reader : public JsonReader {
 public:
  explicit Reader(const LoadOptions& options) : options_(options) {}
  const LoadOptions& options() const { return options_; }

 private:
  const LoadOptions& options_;
};

std::string ResolvePath(const std::string& base_dir, const std::string& path) {
  const fs::path p(path);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (fs::path(base_dir) / p).lexically_normal().string();
}

// Replaces {NAME} placeholders with environment values; errors name the missing variable.
std::optional<std::string> ExpandEnv(Reader& r, const std::string& source,
                                     const std::string& path) {
  std::string out;
  bool ok = true;
  for (size_t i = 0; i < source.size();) {
    if (source[i] != '{') {
      out += source[i++];
      continue;
    }
    const size_t close = source.find('}', i);
    const std::string name =
        close == std::string::npos ? std::string() : source.substr(i + 1, close - i - 1);
    const bool valid_name =
        !name.empty() && (std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_') &&
        std::all_of(name.begin(), name.end(),
                    [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
    if (!valid_name) {
      r.Error(path, "a '{' must start an {ENV_NAME} placeholder (letters, digits, _)");
      return std::nullopt;
    }
    std::optional<std::string> value;
    if (r.options().getenv) {
      value = r.options().getenv(name);
    } else if (const char* v = std::getenv(name.c_str())) {
      value = std::string(v);
    }
    if (!value) {
      r.Error(path, "environment variable " + name + " is not set");
      ok = false;
    } else {
      out += *value;
    }
    i = close + 1;
  }
  if (!ok) return std::nullopt;
  return out;
}

// rtsp://user:pass@host/x -> rtsp://***@host/x
std::string RedactUserInfo(const std::string& url) {
  const size_t scheme_end = url.find("://");
  if (scheme_end == std::string::npos) return url;
  const size_t authority = scheme_end + 3;
  const size_t path_start = url.find('/', authority);
  const size_t at = url.rfind('@', path_start == std::string::npos ? url.size() : path_start);
  if (at == std::string::npos || at < authority) return url;
  return url.substr(0, authority) + "***" + url.substr(at);
}

void ReadFloors(Reader& r, const json& root, IdTable& ids, BuildingData& out) {
  const json* floors = r.Member(root, "", "floors", true);
  if (floors == nullptr) return;
  if (!floors->is_array() || floors->empty()) {
    r.Error("/floors", "must be a non-empty array of floors");
    return;
  }
  for (size_t i = 0; i < floors->size(); ++i) {
    const json& f = (*floors)[i];
    const std::string path = Child("/floors", i);
    if (!r.Object(f, path, {"id", "name", "elevation_m", "height_m", "image"})) continue;
    Floor floor;
    const auto id = r.Id(f, path, "id", true);
    const auto name = r.String(f, path, "name", true);
    const auto elevation = r.Number(f, path, "elevation_m", true);
    const auto height = r.Number(f, path, "height_m", false, JsonReader::Positive());
    if (const json* image = r.Member(f, path, "image", false)) {
      const std::string ipath = Child(path, "image");
      if (r.Object(*image, ipath, {"path", "px_per_m", "origin_px"})) {
        const auto file = r.String(*image, ipath, "path", true);
        const auto px_per_m = r.Number(*image, ipath, "px_per_m", true, JsonReader::Positive());
        const auto origin = r.VectorMember<2>(*image, ipath, "origin_px", true);
        if (file && file->empty()) r.Error(Child(ipath, "path"), "must not be empty");
        if (file && !file->empty() && px_per_m && origin) {
          floor.image = FloorImage{ResolvePath(r.options().base_dir, *file), *px_per_m, *origin};
          if (r.options().check_files && !fs::exists(floor.image->path)) {
            r.Warn(Child(ipath, "path"), "file not found: " + floor.image->path);
          }
        }
      }
    }
    if (!id) continue;
    floor.id = *id;
    floor.name = name.value_or(*id);
    floor.elevation_m = elevation.value_or(0.0);
    floor.height_m = height.value_or(3.0);
    if (ids.Add(*id, out.floors.size(), path)) out.floors.push_back(std::move(floor));
  }
}

void ReadWalls(Reader& r, const json& root, IdTable& floors, BuildingData& out) {
  const json* walls = r.Member(root, "", "walls", false);
  if (walls == nullptr) return;
  if (!walls->is_array()) {
    r.Error("/walls", std::string("must be an array, not ") + TypeName(*walls));
    return;
  }
  for (size_t i = 0; i < walls->size(); ++i) {
    const json& w = (*walls)[i];
    const std::string path = Child("/walls", i);
    if (!r.Object(w, path, {"floor", "polyline", "height_m"})) continue;
    const auto floor = floors.Resolve(r.Id(w, path, "floor", true), Child(path, "floor"));
    const json* line = r.Member(w, path, "polyline", true);
    const auto points = line ? r.Points(*line, Child(path, "polyline"), 2) : std::nullopt;
    const auto height = r.Number(w, path, "height_m", false, JsonReader::Positive());
    if (!floor || !points) continue;
    out.walls.push_back({*floor, *points, height.value_or(out.floors[*floor].height_m)});
  }
}

void ReadAreas(Reader& r, const json& root, IdTable& floors, IdTable& ids, BuildingData& out) {
  const json* areas = r.Member(root, "", "areas", false);
  if (areas == nullptr) return;
  if (!areas->is_array()) {
    r.Error("/areas", std::string("must be an array, not ") + TypeName(*areas));
    return;
  }
  for (size_t i = 0; i < areas->size(); ++i) {
    const json& a = (*areas)[i];
    const std::string path = Child("/areas", i);
    if (!r.Object(a, path, {"id", "name", "floor", "category", "polygon"})) continue;
    const auto id = r.Id(a, path, "id", true);
    const auto name = r.String(a, path, "name", false);
    const auto category = r.String(a, path, "category", false);
    const auto floor = floors.Resolve(r.Id(a, path, "floor", true), Child(path, "floor"));
    const json* poly = r.Member(a, path, "polygon", true);
    const auto polygon = poly ? r.SimplePolygon(*poly, Child(path, "polygon")) : std::nullopt;
    if (!id) continue;
    if (!floor || !polygon) {
      ids.AddBroken(*id, path);
      continue;
    }
    Area area{*id, name.value_or(*id), category.value_or(""), *floor, *polygon};
    if (ids.Add(*id, out.areas.size(), path)) out.areas.push_back(std::move(area));
  }
}

void ReadLandmarks(Reader& r, const json& root, IdTable& floors, IdTable& areas, IdTable& ids,
                   BuildingData& out) {
  const json* landmarks = r.Member(root, "", "landmarks", true);
  if (landmarks == nullptr) return;
  if (!landmarks->is_array() || landmarks->empty()) {
    r.Error("/landmarks", "must be a non-empty array of landmarks");
    return;
  }
  for (size_t i = 0; i < landmarks->size(); ++i) {
    const json& l = (*landmarks)[i];
    const std::string path = Child("/landmarks", i);
    if (!r.Object(l, path, {"id", "name", "floor", "position", "kind", "area"})) continue;
    const auto id = r.Id(l, path, "id", true);
    const auto name = r.String(l, path, "name", false);
    const auto kind = r.String(l, path, "kind", false);
    const auto floor = floors.Resolve(r.Id(l, path, "floor", true), Child(path, "floor"));
    const auto position = r.VectorMember<2>(l, path, "position", true);
    const auto area = areas.Resolve(r.Id(l, path, "area", false), Child(path, "area"));
    if (!id) continue;
    if (!floor || !position) {
      ids.AddBroken(*id, path);
      continue;
    }
    if (name && name->empty()) r.Warn(Child(path, "name"), "empty name: not a destination");
    if (area) {
      const Area& a = out.areas[*area];
      if (a.floor != *floor) {
        r.Error(Child(path, "area"), "area \"" + a.id + "\" is on floor \"" +
                                         out.floors[a.floor].id + "\", not on the landmark's");
        ids.AddBroken(*id, path);
        continue;
      }
      if (!PolygonContains(a.polygon, *position) &&
          DistanceToBoundary(a.polygon, *position) > 0.5) {
        r.Warn(Child(path, "position"), "lies outside its area \"" + a.id + "\"");
      }
    }
    Landmark landmark{*id, name.value_or(""), kind.value_or(""), *floor, *position, area};
    if (ids.Add(*id, out.landmarks.size(), path)) out.landmarks.push_back(std::move(landmark));
  }
}

void ReadLinks(Reader& r, const json& root, IdTable& landmarks, BuildingData& out) {
  const json* links = r.Member(root, "", "links", true);
  if (links == nullptr) return;
  if (!links->is_array()) {
    r.Error("/links", std::string("must be an array, not ") + TypeName(*links));
    return;
  }
  std::map<std::pair<size_t, size_t>, std::string> seen;
  for (size_t i = 0; i < links->size(); ++i) {
    const json& l = (*links)[i];
    const std::string path = Child("/links", i);
    if (!r.Object(l, path, {"from", "to", "length_m", "accessible", "oneway", "kind"})) continue;
    const auto from = landmarks.Resolve(r.Id(l, path, "from", true), Child(path, "from"));
    const auto to = landmarks.Resolve(r.Id(l, path, "to", true), Child(path, "to"));
    const auto length = r.Number(l, path, "length_m", false, JsonReader::Positive());
    const auto accessible = r.Bool(l, path, "accessible");
    const auto oneway = r.Bool(l, path, "oneway");
    const auto kind = r.String(l, path, "kind", false);
    if (!from || !to) continue;
    if (*from == *to) {
      r.Error(Child(path, "to"), "a link must join two different landmarks");
      continue;
    }
    const Landmark& a = out.landmarks[*from];
    const Landmark& b = out.landmarks[*to];
    Link link{
        *from, *to, 0.0, accessible.value_or(true), oneway.value_or(false), kind.value_or("")};
    if (a.floor != b.floor) {
      if (!length) {
        if (r.Member(l, path, "length_m", false) == nullptr) {
          r.Error(Child(path, "length_m"), "is required for a link between floors (\"" +
                                               out.floors[a.floor].id + "\" to \"" +
                                               out.floors[b.floor].id + "\")");
        }
        continue;
      }
      link.length_m = *length;
    } else {
      const double straight = (a.position - b.position).norm();
      if (length && *length < straight - 0.01) {
        r.Warn(Child(path, "length_m"), "is shorter than the straight distance " +
                                            FormatNumber(straight) + " m between its landmarks");
      }
      if (!length && straight <= 0.0) {
        r.Error(path, "its landmarks are at the same position; give length_m");
        continue;
      }
      link.length_m = length.value_or(straight);
    }
    const auto key = std::minmax(*from, *to);
    if (const auto [it, inserted] = seen.emplace(key, path); !inserted) {
      r.Warn(path, "joins the same landmarks as " + it->second);
    }
    out.links.push_back(link);
  }
}

void WarnIfDisconnected(Reader& r, const BuildingData& b) {
  std::vector<std::pair<size_t, size_t>> edges;
  for (const Link& l : b.links) edges.emplace_back(l.from, l.to);
  const auto parts = ConnectedComponents(b.landmarks.size(), edges);
  if (parts.size() <= 1) return;
  std::string message =
      "the landmark graph is not connected: " + std::to_string(parts.size()) + " parts";
  for (size_t p = 0; p < parts.size(); ++p) {
    message += p == 0 ? ": [" : "; [";
    for (size_t k = 0; k < parts[p].size() && k < 6; ++k) {
      message += (k ? ", " : "") + b.landmarks[parts[p][k]].id;
    }
    if (parts[p].size() > 6) message += ", ... " + std::to_string(parts[p].size()) + " in all";
    message += "]";
  }
  r.Warn("/links", message);
}

std::optional<std::string> ReadSource(Reader& r, const json& c, const std::string& path,
                                      std::string* redacted) {
  const auto source = r.String(c, path, "source", true);
  if (!source) return std::nullopt;
  const std::string spath = Child(path, "source");
  const std::string& s = *source;
  if (s.rfind("rtsp://", 0) == 0 || s.rfind("rtsps://", 0) == 0) {
    const size_t host_start = s.find("://") + 3;
    if (s.size() <= host_start) {
      r.Error(spath, "an rtsp URL needs a host");
      return std::nullopt;
    }
    const std::string authority = s.substr(host_start, s.find('/', host_start) - host_start);
    if (const size_t at = authority.rfind('@'); at != std::string::npos) {
      const std::string userinfo = authority.substr(0, at);
      if (userinfo.find(':') != std::string::npos && userinfo.find('{') == std::string::npos) {
        r.Warn(spath, "has a password written in the file; use an {ENV_NAME} placeholder");
      }
    }
    *redacted = RedactUserInfo(s);
    return ExpandEnv(r, s, spath);
  }
  if (s.rfind("v4l2:", 0) == 0) {
    if (s.size() <= 5) {
      r.Error(spath, "v4l2: needs a device, e.g. v4l2:/dev/video0");
      return std::nullopt;
    }
    *redacted = s;
    return s;
  }
  if (s.rfind("file:", 0) == 0) {
    const std::string file = s.substr(5);
    if (file.empty()) {
      r.Error(spath, "file: needs a path");
      return std::nullopt;
    }
    const std::string resolved = ResolvePath(r.options().base_dir, file);
    // A printf-style image sequence ("frames/%05d.png") cannot be checked for existence.
    if (r.options().check_files && file.find('%') == std::string::npos && !fs::exists(resolved)) {
      r.Warn(spath, "file not found: " + resolved);
    }
    *redacted = "file:" + resolved;
    return "file:" + resolved;
  }
  r.Error(spath, "must start with rtsp://, rtsps://, v4l2: or file:");
  return std::nullopt;
}

std::optional<Eigen::Matrix3d> ReadRotation(Reader& r, const json& c, const std::string& path) {
  const json* rotation = r.Member(c, path, "rotation", false);
  const json* matrix = r.Member(c, path, "cam_from_floor", false);
  if (rotation && matrix) {
    r.Error(Child(path, "cam_from_floor"), "give either rotation or cam_from_floor, not both");
    return std::nullopt;
  }
  if (rotation) {
    const std::string rpath = Child(path, "rotation");
    if (!r.Object(*rotation, rpath, {"yaw_deg", "pitch_deg", "roll_deg"})) return std::nullopt;
    const auto yaw =
        r.Number(*rotation, rpath, "yaw_deg", true, JsonReader::Between(-360.0, 360.0));
    const auto pitch =
        r.Number(*rotation, rpath, "pitch_deg", true, JsonReader::Between(-90.0, 90.0));
    const auto roll =
        r.Number(*rotation, rpath, "roll_deg", false, JsonReader::Between(-180.0, 180.0));
    if (!yaw || !pitch) return std::nullopt;
    return CamFromFloorRotation(*yaw, *pitch, roll.value_or(0.0));
  }
  if (matrix) {
    const std::string mpath = Child(path, "cam_from_floor");
    const auto m = r.Vector<9>(*matrix, mpath);
    if (!m) return std::nullopt;
    Eigen::Matrix3d rot;
    rot << (*m)[0], (*m)[1], (*m)[2], (*m)[3], (*m)[4], (*m)[5], (*m)[6], (*m)[7], (*m)[8];
    if (!IsRotationMatrix(rot, 1e-3)) {
      r.Error(mpath, "is not a rotation (rows must be orthonormal, determinant +1)");
      return std::nullopt;
    }
    return NearestRotation(rot);
  }
  return std::nullopt;
}

void ReadCameras(Reader& r, const json& root, IdTable& floors, IdTable& ids, BuildingData& out) {
  const json* cameras = r.Member(root, "", "cameras", false);
  if (cameras == nullptr) return;
  if (!cameras->is_array()) {
    r.Error("/cameras", std::string("must be an array, not ") + TypeName(*cameras));
    return;
  }
  for (size_t i = 0; i < cameras->size(); ++i) {
    const json& c = (*cameras)[i];
    const std::string path = Child("/cameras", i);
    if (!r.Object(c, path,
                  {"id", "name", "floor", "source", "fps", "intrinsics", "position", "rotation",
                   "cam_from_floor"})) {
      continue;
    }
    Camera camera;
    const auto id = r.Id(c, path, "id", true);
    const auto name = r.String(c, path, "name", false);
    const auto floor = floors.Resolve(r.Id(c, path, "floor", true), Child(path, "floor"));
    const auto source = ReadSource(r, c, path, &camera.source_redacted);
    const auto fps = r.Number(c, path, "fps", false, JsonReader::PositiveAtMost(60.0));
    const json* kj = r.Member(c, path, "intrinsics", true);
    const auto intrinsics = kj ? ReadIntrinsics(r, *kj, Child(path, "intrinsics")) : std::nullopt;
    const auto position = r.VectorMember<3>(c, path, "position", true);
    const auto rotation = ReadRotation(r, c, path);
    if (!id) continue;
    if (!floor || !source || !intrinsics || !position) {
      ids.AddBroken(*id, path);
      continue;
    }
    camera.id = *id;
    camera.name = name.value_or(*id);
    camera.floor = *floor;
    camera.source = *source;
    camera.fps = fps.value_or(2.0);
    camera.intrinsics = *intrinsics;
    camera.position_in_floor = *position;
    if (rotation) camera.cam_from_floor = CamFromFloor(*rotation, *position);
    if (ids.Add(*id, out.cameras.size(), path)) out.cameras.push_back(std::move(camera));
  }
}

std::optional<PoiPlane> ReadPlane(Reader& r, const json& j, const std::string& path) {
  if (!r.Object(j, path, {"normal", "up", "width_m", "height_m"})) return std::nullopt;
  const auto normal = r.VectorMember<3>(j, path, "normal", true);
  const auto up = r.VectorMember<3>(j, path, "up", true);
  const auto width = r.Number(j, path, "width_m", true, JsonReader::Positive());
  const auto height = r.Number(j, path, "height_m", true, JsonReader::Positive());
  if (!normal || !up || !width || !height) return std::nullopt;
  if (normal->norm() < 1e-9) {
    r.Error(Child(path, "normal"), "must not be the zero vector");
    return std::nullopt;
  }
  if (up->norm() < 1e-9) {
    r.Error(Child(path, "up"), "must not be the zero vector");
    return std::nullopt;
  }
  const Eigen::Vector3d n = normal->normalized();
  const Eigen::Vector3d u = up->normalized();
  if (std::abs(n.dot(u)) > 0.99) {
    r.Error(Child(path, "up"), "must not be parallel to normal");
    return std::nullopt;
  }
  if (std::abs(n.dot(u)) > std::sin(M_PI / 180.0)) {
    r.Warn(Child(path, "up"),
           "is not perpendicular to normal; its component along normal is dropped");
  }
  return PoiPlane{n, (u - n.dot(u) * n).normalized(), *width, *height};
}

// Warns when a POI's centre does not project into its view region of a camera with a known pose.
void CheckViewAgainstPose(Reader& r, const Poi& poi, const PoiView& view, const Camera& camera,
                          const std::string& path) {
  if (!camera.cam_from_floor) return;
  const Eigen::Vector3d in_cam = *camera.cam_from_floor * poi.position_in_floor;
  const auto pixel = ProjectToPixel(camera.intrinsics, in_cam);
  if (!pixel) {
    r.Warn(path, "the POI's position is behind camera \"" + camera.id + "\"");
    return;
  }
  const double diagonal = std::hypot(camera.intrinsics.width, camera.intrinsics.height);
  if (!PolygonContains(view.region_px, *pixel) &&
      DistanceToBoundary(view.region_px, *pixel) > 0.1 * diagonal) {
    r.Warn(path, "the POI's position projects to pixel (" + FormatNumber(pixel->x()) + ", " +
                     FormatNumber(pixel->y()) + ") of camera \"" + camera.id +
                     "\", far outside this region: check the camera's pose or the POI");
  }
}

void ReadPois(Reader& r, const json& root, IdTable& floors, IdTable& landmarks, IdTable& cameras,
              IdTable& ids, BuildingData& out) {
  const json* pois = r.Member(root, "", "pois", false);
  if (pois == nullptr) return;
  if (!pois->is_array()) {
    r.Error("/pois", std::string("must be an array, not ") + TypeName(*pois));
    return;
  }
  for (size_t i = 0; i < pois->size(); ++i) {
    const json& p = (*pois)[i];
    const std::string path = Child("/pois", i);
    if (!r.Object(p, path, {"id", "name", "floor", "position", "plane", "landmark", "views"})) {
      continue;
    }
    Poi poi;
    const auto id = r.Id(p, path, "id", true);
    const auto name = r.String(p, path, "name", false);
    const auto floor = floors.Resolve(r.Id(p, path, "floor", true), Child(path, "floor"));
    const auto position = r.VectorMember<3>(p, path, "position", true);
    const json* pj = r.Member(p, path, "plane", false);
    const auto plane = pj ? ReadPlane(r, *pj, Child(path, "plane")) : std::nullopt;
    const auto landmark =
        landmarks.Resolve(r.Id(p, path, "landmark", false), Child(path, "landmark"));
    bool ok = id && floor && position && (pj == nullptr || plane);
    if (landmark && floor && out.landmarks[*landmark].floor != *floor) {
      r.Error(Child(path, "landmark"),
              "landmark \"" + out.landmarks[*landmark].id + "\" is on another floor than the POI");
      ok = false;
    }
    if (position) poi.position_in_floor = *position;
    const json* views = r.Member(p, path, "views", true);
    const std::string vpath = Child(path, "views");
    if (views != nullptr && !views->is_object()) {
      r.Error(vpath, "must be an object mapping camera ids to polygons");
      ok = false;
    } else if (views != nullptr) {
      if (views->empty()) r.Warn(vpath, "names no camera: the POI cannot be used to locate");
      for (const auto& [camera_id, polygon] : views->items()) {
        const std::string cpath = Child(vpath, camera_id);
        const auto camera = cameras.Resolve(camera_id, cpath);
        const auto region = r.SimplePolygon(polygon, cpath);
        if (!camera || !region) {
          ok = false;
          continue;
        }
        const Camera& cam = out.cameras[*camera];
        bool inside = true;
        for (size_t k = 0; k < region->size(); ++k) {
          if (!cam.intrinsics.Contains((*region)[k])) {
            r.Error(Child(cpath, k), "point (" + FormatNumber((*region)[k].x()) + ", " +
                                         FormatNumber((*region)[k].y()) +
                                         ") lies outside camera \"" + cam.id + "\"'s " +
                                         std::to_string(cam.intrinsics.width) + "x" +
                                         std::to_string(cam.intrinsics.height) + " image");
            inside = false;
          }
        }
        if (!inside) {
          ok = false;
          continue;
        }
        if (floor && cam.floor != *floor) {
          r.Warn(cpath, "camera \"" + cam.id + "\" is on another floor than the POI");
        }
        poi.views.push_back({*camera, *region});
        if (position) CheckViewAgainstPose(r, poi, poi.views.back(), cam, cpath);
      }
    }
    if (!ok) {
      if (id) ids.AddBroken(*id, path);
      continue;
    }
    poi.id = *id;
    poi.name = name.value_or(*id);
    poi.floor = *floor;
    poi.plane = plane;
    poi.landmark = landmark;
    if (ids.Add(*id, out.pois.size(), path)) out.pois.push_back(std::move(poi));
  }
}

void CheckBuildingId(Reader& r, const std::optional<std::string>& id) {
  if (!id) return;
  const bool ok =
      !id->empty() && id->size() <= 64 && std::all_of(id->begin(), id->end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_';
      });
  if (!ok) r.Error("/id", "must match [a-z0-9-_]{1,64}");
}

}  // namespace

std::optional<std::string> LoadOptions::Check() const {
  if (max_bytes == 0) return "max_bytes must be > 0";
  if (max_depth < 4) return "max_depth must be >= 4";
  return std::nullopt;
}

LoadResult LoadBuildingText(std::string_view text, const LoadOptions& options) {
  LoadResult result;
  if (const auto bad = options.Check()) {
    result.errors.push_back({"", "invalid load options: " + *bad});
    return result;
  }
  const auto parsed = ParseJson(text, options.max_bytes, options.max_depth, result.errors);
  if (!parsed) return result;
  const json& root = *parsed;

  Reader r(options);
  BuildingData data;
  if (!r.Object(root, "",
                {"format", "id", "name", "floors", "walls", "areas", "landmarks", "links",
                 "cameras", "pois"})) {
    result.errors = std::move(r.errors());
    return result;
  }
  if (const auto format = r.String(root, "", "format", true);
      format && *format != "camnav.building/1") {
    r.Error("/format", "must be \"camnav.building/1\", not \"" + *format + "\"");
  }
  const auto id = r.String(root, "", "id", true);
  CheckBuildingId(r, id);
  const auto name = r.String(root, "", "name", true);
  data.id = id.value_or("");
  data.name = name.value_or("");

  IdTable floors(r, "floor");
  IdTable areas(r, "area");
  IdTable landmarks(r, "landmark");
  IdTable cameras(r, "camera");
  IdTable pois(r, "POI");
  ReadFloors(r, root, floors, data);
  ReadWalls(r, root, floors, data);
  ReadAreas(r, root, floors, areas, data);
  ReadLandmarks(r, root, floors, areas, landmarks, data);
  ReadLinks(r, root, landmarks, data);
  if (r.errors().empty()) WarnIfDisconnected(r, data);
  ReadCameras(r, root, floors, cameras, data);
  ReadPois(r, root, floors, landmarks, cameras, pois, data);

  result.warnings = std::move(r.warnings());
  result.errors = std::move(r.errors());
  if (result.errors.empty()) result.building = std::make_shared<const Building>(std::move(data));
  return result;
}

std::optional<Intrinsics> LoadIntrinsicsFile(const std::string& path,
                                             std::vector<Problem>& errors) {
  std::string text;
  if (!ReadTextFile(path, size_t{1} << 20, text, errors)) return std::nullopt;
  const auto parsed = ParseJson(text, size_t{1} << 20, 8, errors);
  if (!parsed) return std::nullopt;
  return IntrinsicsFromJson(*parsed, "", errors);
}

LoadResult LoadBuildingFile(const std::string& path, LoadOptions options) {
  LoadResult result;
  std::string text;
  if (!ReadTextFile(path, options.max_bytes, text, result.errors)) return result;
  options.base_dir = fs::path(path).parent_path().string();
  if (options.base_dir.empty()) options.base_dir = ".";
  return LoadBuildingText(text, options);
}

BuildingSummary Summarize(const Building& b) {
  BuildingSummary s;
  s.floors = b.floors().size();
  s.walls = b.walls().size();
  s.areas = b.areas().size();
  s.landmarks = b.landmarks().size();
  s.links = b.links().size();
  s.cameras = b.cameras().size();
  s.pois = b.pois().size();
  for (const Landmark& l : b.landmarks())
    if (!l.name.empty()) ++s.destinations;
  return s;
}

}  // namespace camnav::config
