// JSON views of localization and navigation results: the `camnav locate --json` answer (also
// `POST /api/v1/locate`) and the per-frame line of `camnav replay` (also the WebSocket `update`),
// in the fields of docs/interfaces.md.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "core/building/building.h"
#include "core/locate/fix.h"
#include "core/nav/session.h"

namespace camnav::config {

// A successful fix: ok, floor, position, heading_deg, camera, poi, method, inliers, ... and
// stages_ms (without the phone features' time, which the caller adds).
nlohmann::json FixJson(const Building& building, const Fix& fix);

// {"code", "message"} of a failed fix.
nlohmann::json FixErrorJson(const Fix& fix);

// A route: ok, length_m, landmarks [{id, floor, position}], instructions [{action, at,
// distance_m, text}] (camnav route --json, GET /api/v1/route).
nlohmann::json RouteJson(const Building& building, const Route& route);

// frame, t, state, floor, position, heading_deg, area, remaining_m, instruction, route, and
// what camnav adds: position_sigma_m, since_fix_s, fix (the frame's localization outcome),
// stages_ms. Unknown values are null.
nlohmann::json NavUpdateJson(const Building& building, const NavUpdate& update);

// The semantic map (camnav replay --semantic-out, GET /api/v1/semantic-map): {"building",
// "floors": [{"floor", "points", "areas": [{"area", "name", "points"}]}] (the unlabelled last,
// area null), "points": [{"floor", "position", "area", "seen_from", "t", "pixel"}]}; points only
// on `floor` and in `area` when given, at most `max_points` of them ("truncated": true then).
nlohmann::json SemanticMapJson(const Building& building, const SemanticMap& map,
                               std::optional<size_t> floor = std::nullopt,
                               std::optional<size_t> area = std::nullopt,
                               size_t max_points = 20000);

// The sensor readings a phone sends with a frame (a WebSocket frame header, a sensors.jsonl
// line), into `frame`: "gravity" (three numbers, m/s^2, the phone camera's axes) and "attitude"
// (four numbers, a unit quaternion [w, x, y, z], ref_from_cam), each optional or null. On bad
// input, the field's name ("gravity" or "attitude") and what is wrong with it.
struct SensorFieldError {
  std::string field;
  std::string message;
  // The WebSocket error code: BAD_ and the field (BAD_GRAVITY, BAD_ATTITUDE, BAD_STEPS).
  std::string Code() const;
};
std::optional<SensorFieldError> ReadPhoneSensors(const nlohmann::json& header, PhoneFrame& frame);

}  // namespace camnav::config
