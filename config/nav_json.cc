#include "config/nav_json.h"

#include <cctype>
#include <cmath>

#include <nlohmann/json.hpp>

namespace camnav::config {

using nlohmann::json;

json FixJson(const Building& b, const Fix& fix) {
  const Eigen::Vector3d& p = fix.position_in_floor;
  return {{"ok", true},
          {"floor", b.floors()[fix.floor].id},
          {"position", {p.x(), p.y(), p.z()}},
          {"heading_deg", fix.heading_deg},
          {"camera", fix.camera ? json(b.cameras()[*fix.camera].id) : json(nullptr)},
          {"poi", fix.poi ? json(b.pois()[*fix.poi].id) : json(nullptr)},
          {"method", fix.method},
          {"inliers", fix.inliers},
          {"matches", fix.matches},
          {"median_reprojection_px", fix.median_reprojection_px},
          {"position_sigma_m", std::sqrt(std::max(0.0, fix.position_covariance.trace()))},
          {"appearance_ncc", fix.appearance_ncc},
          {"area", fix.area ? json(b.areas()[*fix.area].id) : json(nullptr)},
          {"stages_ms",
           {{"match", fix.stages.match_ms},
            {"pose", fix.stages.pose_ms},
            {"align", fix.stages.align_ms},
            {"check", fix.stages.check_ms}}}};
}

json RouteJson(const Building& b, const Route& r) {
  json out = {{"ok", true},
              {"length_m", r.length_m},
              {"landmarks", json::array()},
              {"instructions", json::array()}};
  for (size_t l : r.landmarks) {
    const Landmark& m = b.landmarks()[l];
    out["landmarks"].push_back({{"id", m.id},
                                {"floor", b.floors()[m.floor].id},
                                {"position", {m.position.x(), m.position.y()}}});
  }
  for (const Instruction& i : r.instructions) {
    out["instructions"].push_back({{"action", i.action},
                                   {"at", b.landmarks()[i.at_landmark].id},
                                   {"distance_m", i.distance_m},
                                   {"text", i.text}});
  }
  return out;
}

json FixErrorJson(const Fix& fix) { return {{"code", fix.failure}, {"message", fix.message}}; }

namespace {

json Round(double value, double step) { return std::round(value / step) * step; }

json FixOutcome(const Building& b, const Fix& fix) {
  if (!fix.ok) return {{"ok", false}, {"error", FixErrorJson(fix)}};
  return {{"ok", true},
          {"method", fix.method},
          {"camera", fix.camera ? json(b.cameras()[*fix.camera].id) : json(nullptr)},
          {"poi", fix.poi ? json(b.pois()[*fix.poi].id) : json(nullptr)},
          {"inliers", fix.inliers},
          {"position", {fix.position_in_floor.x(), fix.position_in_floor.y()}},
          {"heading_deg", fix.heading_deg}};
}

}  // namespace

json NavUpdateJson(const Building& b, const NavUpdate& u) {
  json out = {
      {"frame", u.frame},
      {"t", u.t_s},
      {"state", NavStateName(u.state)},
      {"floor", u.floor ? json(b.floors()[*u.floor].id) : json(nullptr)},
      {"position", nullptr},
      {"heading_deg", u.heading_deg ? json(*u.heading_deg) : json(nullptr)},
      {"area", u.area ? json(b.areas()[*u.area].id) : json(nullptr)},
      {"area_name", u.area ? json(b.areas()[*u.area].name) : json(nullptr)},
      {"remaining_m", nullptr},
      {"instruction", nullptr},
      {"route", json::array()},
      {"position_sigma_m", u.position ? json(u.position_sigma_m) : json(nullptr)},
      {"since_fix_s", u.position ? json(u.since_fix_s) : json(nullptr)},
      {"fix", u.fix ? FixOutcome(b, *u.fix) : json(nullptr)},
      {"source", u.source.empty() ? json(nullptr) : json(u.source)},
      {"tracked_points", u.tracked_points},
      {"cameras_tried", u.cameras_tried},
      {"stages_ms", {{"features", u.features_ms}, {"locate", u.locate_ms}, {"track", u.track_ms}}}};
  if (u.position) out["position"] = {u.position->x(), u.position->y()};
  if (u.guidance) {
    const Guidance& g = *u.guidance;
    if (g.state == "no-route") {
      out["guidance_error"] = g.message;
    } else {
      out["remaining_m"] = Round(g.remaining_m, 0.01);
      if (g.next) {
        out["instruction"] = {{"action", g.next->action},
                              {"text", g.text},
                              {"distance_m", Round(g.to_next_m, 0.1)},
                              {"landmark", b.landmarks()[g.next->at_landmark].id}};
      }
    }
    if (g.replanned) out["replanned"] = true;
  }
  for (const Eigen::Vector2d& p : u.route) out["route"].push_back({p.x(), p.y()});
  return out;
}

json SemanticMapJson(const Building& b, const SemanticMap& map, std::optional<size_t> floor,
                     std::optional<size_t> area, size_t max_points) {
  json floors = json::array();
  for (size_t f = 0; f < b.floors().size(); ++f) {
    if (floor && f != *floor) continue;
    json areas = json::array();
    size_t total = 0;
    for (const AreaCount& c : map.Counts(f)) {
      total += c.points;
      areas.push_back({{"area", c.area ? json(b.areas()[*c.area].id) : json(nullptr)},
                       {"name", c.area ? json(b.areas()[*c.area].name) : json(nullptr)},
                       {"points", c.points}});
    }
    floors.push_back({{"floor", b.floors()[f].id}, {"points", total}, {"areas", areas}});
  }
  json points = json::array();
  bool truncated = false;
  for (const auto& [id, p] : map.points()) {
    if ((floor && p.floor != *floor) || (area && p.area != area)) continue;
    if (points.size() == max_points) {
      truncated = true;
      break;
    }
    const Eigen::Vector3d& x = p.position_in_floor;
    const Eigen::Vector3d& c = p.seen_from_in_floor;
    points.push_back(
        {{"floor", b.floors()[p.floor].id},
         {"position", {Round(x.x(), 0.001), Round(x.y(), 0.001), Round(x.z(), 0.001)}},
         {"area", p.area ? json(b.areas()[*p.area].id) : json(nullptr)},
         {"seen_from", {Round(c.x(), 0.001), Round(c.y(), 0.001), Round(c.z(), 0.001)}},
         {"t", p.seen_t_s},
         {"pixel", {Round(p.seen_pixel.x(), 0.01), Round(p.seen_pixel.y(), 0.01)}}});
  }
  return {{"building", b.id()}, {"floors", floors}, {"points", points}, {"truncated", truncated}};
}

std::string SensorFieldError::Code() const {
  std::string code = "BAD_";
  for (const char c : field) code += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return code;
}

std::optional<SensorFieldError> ReadPhoneSensors(const json& header, PhoneFrame& frame) {
  const auto numbers = [&](const char* key, size_t n) -> std::optional<std::vector<double>> {
    const json& v = header[key];
    if (!v.is_array() || v.size() != n) return std::nullopt;
    std::vector<double> out;
    for (const json& x : v) {
      if (!x.is_number()) return std::nullopt;
      out.push_back(x.get<double>());
    }
    return out;
  };
  if (header.contains("gravity") && !header["gravity"].is_null()) {
    const auto g = numbers("gravity", 3);
    if (!g) return SensorFieldError{"gravity", "\"gravity\" must be three numbers (m/s^2)"};
    frame.gravity_in_phone = Eigen::Vector3d((*g)[0], (*g)[1], (*g)[2]);
    if (const auto bad = CheckGravity(frame.gravity_in_phone)) {
      return SensorFieldError{"gravity", *bad};
    }
  }
  if (header.contains("attitude") && !header["attitude"].is_null()) {
    const auto q = numbers("attitude", 4);
    if (!q) {
      return SensorFieldError{"attitude",
                              "\"attitude\" must be four numbers (a quaternion [w, x, y, z])"};
    }
    frame.attitude = Eigen::Vector4d((*q)[0], (*q)[1], (*q)[2], (*q)[3]);
    if (const auto bad = CheckAttitude(frame.attitude)) return SensorFieldError{"attitude", *bad};
  }
  if (header.contains("steps") && !header["steps"].is_null()) {
    const json& v = header["steps"];
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0) {
      return SensorFieldError{"steps",
                              "\"steps\" must be a number >= 0 (the pedometer's count of steps)"};
    }
    frame.steps = v.get<double>();
  }
  return std::nullopt;
}

}  // namespace camnav::config
