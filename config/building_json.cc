#include "config/building_json.h"

#include <nlohmann/json.hpp>

#include "config/json_reader.h"

namespace camnav::config {
namespace {

using nlohmann::json;

json Point(const Eigen::Vector2d& p) { return json::array({p.x(), p.y()}); }
json Point(const Eigen::Vector3d& p) { return json::array({p.x(), p.y(), p.z()}); }
json Points(const std::vector<Eigen::Vector2d>& points);

}  // namespace

json IntrinsicsJson(const Intrinsics& k) {
  return {{"width", k.width},
          {"height", k.height},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"distortion", json::array({k.distortion[0], k.distortion[1], k.distortion[2],
                                      k.distortion[3], k.distortion[4]})}};
}

namespace {

json Points(const std::vector<Eigen::Vector2d>& points) {
  json out = json::array();
  for (const auto& p : points) out.push_back(Point(p));
  return out;
}

}  // namespace

json PublicBuildingJson(const Building& b) {
  json out = {{"format", "camnav.building/1"}, {"id", b.id()}, {"name", b.name()}};
  json floors = json::array();
  for (const Floor& f : b.floors()) {
    json floor = {
        {"id", f.id}, {"name", f.name}, {"elevation_m", f.elevation_m}, {"height_m", f.height_m}};
    if (f.image) {
      floor["image"] = {{"px_per_m", f.image->px_per_m}, {"origin_px", Point(f.image->origin_px)}};
    }
    floors.push_back(std::move(floor));
  }
  out["floors"] = std::move(floors);
  json walls = json::array();
  for (const Wall& w : b.walls()) {
    walls.push_back({{"floor", b.floors()[w.floor].id},
                     {"polyline", Points(w.polyline)},
                     {"height_m", w.height_m}});
  }
  out["walls"] = std::move(walls);
  json areas = json::array();
  for (const Area& a : b.areas()) {
    areas.push_back({{"id", a.id},
                     {"name", a.name},
                     {"floor", b.floors()[a.floor].id},
                     {"category", a.category},
                     {"polygon", Points(a.polygon)}});
  }
  out["areas"] = std::move(areas);
  json landmarks = json::array();
  for (const Landmark& l : b.landmarks()) {
    json lm = {{"id", l.id}, {"floor", b.floors()[l.floor].id}, {"position", Point(l.position)}};
    if (!l.name.empty()) lm["name"] = l.name;
    if (!l.kind.empty()) lm["kind"] = l.kind;
    if (l.area) lm["area"] = b.areas()[*l.area].id;
    landmarks.push_back(std::move(lm));
  }
  out["landmarks"] = std::move(landmarks);
  json links = json::array();
  for (const Link& l : b.links()) {
    json link = {{"from", b.landmarks()[l.from].id},
                 {"to", b.landmarks()[l.to].id},
                 {"length_m", l.length_m},
                 {"accessible", l.accessible},
                 {"oneway", l.oneway}};
    if (!l.kind.empty()) link["kind"] = l.kind;
    links.push_back(std::move(link));
  }
  out["links"] = std::move(links);
  json cameras = json::array();
  for (const Camera& c : b.cameras()) {
    json cam = {{"id", c.id},
                {"name", c.name},
                {"floor", b.floors()[c.floor].id},
                {"fps", c.fps},
                {"position", Point(c.position_in_floor)},
                {"intrinsics", IntrinsicsJson(c.intrinsics)}};
    if (c.cam_from_floor) {
      json m = json::array();
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) m.push_back(c.cam_from_floor->rotation(r, k));
      }
      cam["cam_from_floor"] = std::move(m);
    }
    cameras.push_back(std::move(cam));
  }
  out["cameras"] = std::move(cameras);
  json pois = json::array();
  for (const Poi& p : b.pois()) {
    json poi = {{"id", p.id},
                {"name", p.name},
                {"floor", b.floors()[p.floor].id},
                {"position", Point(p.position_in_floor)}};
    if (p.landmark) poi["landmark"] = b.landmarks()[*p.landmark].id;
    if (p.plane) {
      poi["plane"] = {{"normal", Point(p.plane->normal_in_floor)},
                      {"up", Point(p.plane->up_in_floor)},
                      {"width_m", p.plane->width_m},
                      {"height_m", p.plane->height_m}};
    }
    json views = json::object();
    for (const PoiView& v : p.views) views[b.cameras()[v.camera].id] = Points(v.region_px);
    poi["views"] = std::move(views);
    pois.push_back(std::move(poi));
  }
  out["pois"] = std::move(pois);
  return out;
}

json RigidJson(const Rigid3d& t) {
  json r = json::array();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.push_back(t.rotation(i, j));
  }
  return {{"rotation", std::move(r)}, {"translation", Point(t.translation)}};
}

json ProblemsJson(const std::vector<Problem>& problems) {
  json out = json::array();
  for (const Problem& p : problems) out.push_back({{"path", p.path}, {"message", p.message}});
  return out;
}

json SummaryJson(const BuildingSummary& s) {
  return {{"floors", s.floors}, {"walls", s.walls},
          {"areas", s.areas},   {"landmarks", s.landmarks},
          {"links", s.links},   {"cameras", s.cameras},
          {"pois", s.pois},     {"destinations", s.destinations}};
}

std::optional<Intrinsics> IntrinsicsFromJson(const nlohmann::json& j, const std::string& path,
                                             std::vector<Problem>& errors) {
  JsonReader r;
  auto k = ReadIntrinsics(r, j, path);
  for (auto& e : r.errors()) errors.push_back(std::move(e));
  return r.errors().empty() && errors.empty() ? k : std::nullopt;
}

}  // namespace camnav::config
