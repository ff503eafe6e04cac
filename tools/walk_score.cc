#include "tools/walk_score.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/geometry/polygon.h"
#include "core/sim/motion.h"
#include "tools/commands.h"

namespace camnav::tools {
namespace {

using nlohmann::json;

Eigen::Vector2d Xy(const json& v) { return {v[0].get<double>(), v[1].get<double>()}; }

Eigen::Vector3d Xyz(const json& v) {
  return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

// The truth line's pose (rotation row-major).
Rigid3d PoseOf(const json& truth_line) {
  Rigid3d pose;
  const json& r = truth_line["cam_from_floor"]["rotation"];
  for (int i = 0; i < 9; ++i) pose.rotation(i / 3, i % 3) = r[static_cast<size_t>(i)].get<double>();
  pose.translation = Xyz(truth_line["cam_from_floor"]["translation"]);
  return pose;
}

// Distance along the ray to where it meets the rectangle from `corner` spanned by `u_edge` and
// `v_edge` (either side; none when parallel or beside it).
std::optional<double> RectangleHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& d,
                                   const Eigen::Vector3d& corner, const Eigen::Vector3d& u_edge,
                                   const Eigen::Vector3d& v_edge) {
  const Eigen::Vector3d n = u_edge.cross(v_edge);
  const double den = d.dot(n);
  if (std::abs(den) < 1e-12) return std::nullopt;
  const double t = (corner - origin).dot(n) / den;
  const Eigen::Vector3d r = origin + t * d - corner;
  const double u = r.dot(u_edge) / u_edge.squaredNorm();
  const double v = r.dot(v_edge) / v_edge.squaredNorm();
  if (u < 0 || u > 1 || v < 0 || v > 1) return std::nullopt;
  return t;
}

// Distance along the unit ray to the first surface of `floor` (floor, ceiling, walls, POI
// boards) more than 2 cm away.
std::optional<double> FirstHit(const Building& b, size_t floor, const Eigen::Vector3d& origin,
                               const Eigen::Vector3d& d) {
  std::optional<double> best;
  const auto keep = [&](double t) {
    if (t > 0.02 && (!best || t < *best)) best = t;
  };
  if (std::abs(d.z()) > 1e-12) {
    for (const double z : {0.0, b.floors()[floor].height_m}) keep((z - origin.z()) / d.z());
  }
  for (const Wall& w : b.walls()) {
    if (w.floor != floor) continue;
    for (size_t i = 0; i + 1 < w.polyline.size(); ++i) {
      const Eigen::Vector2d e = w.polyline[i + 1] - w.polyline[i];
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;
      const Eigen::Vector2d ap = w.polyline[i] - origin.head<2>();
      const double t = (ap.x() * e.y() - ap.y() * e.x()) / den;
      const double u = (ap.x() * d.y() - ap.y() * d.x()) / den;
      const double z = origin.z() + t * d.z();
      if (u >= 0 && u <= 1 && z >= 0 && z <= w.height_m) keep(t);
    }
  }
  for (const Poi& p : b.pois()) {
    if (p.floor != floor || !p.plane) continue;
    const Eigen::Vector3d& up = p.plane->up_in_floor;
    const Eigen::Vector3d right = up.cross(p.plane->normal_in_floor);
    const Eigen::Vector3d corner =
        p.position_in_floor - 0.5 * p.plane->width_m * right - 0.5 * p.plane->height_m * up;
    if (const auto t =
            RectangleHit(origin, d, corner, p.plane->width_m * right, p.plane->height_m * up)) {
      keep(*t);
    }
  }
  return best;
}

std::string AreaName(const Building& b, std::optional<size_t> area) {
  return area ? b.areas()[*area].id : std::string("-");
}

}  // namespace

std::optional<size_t> NearestLandmark(const Building& b, const json& truth0) {
  const auto floor = b.FindFloor(truth0["floor"].get<std::string>());
  if (!floor) return std::nullopt;
  const Eigen::Vector2d at = Xy(truth0["position"]);
  std::optional<size_t> best;
  for (size_t l = 0; l < b.landmarks().size(); ++l) {
    if (b.landmarks()[l].floor != *floor) continue;
    if (!best ||
        (b.landmarks()[l].position - at).norm() < (b.landmarks()[*best].position - at).norm()) {
      best = l;
    }
  }
  return best;
}

WalkScore ScoreWalk(const Building& b, const std::vector<json>& truth,
                    const std::vector<json>& track, const Route* reference,
                    const WalkScoreOptions& o) {
  WalkScore s;
  const size_t n = std::min(truth.size(), track.size());
  s.frames = static_cast<int>(n);
  // The destination as the session resolved it: the landmark of its last instruction.
  std::optional<Eigen::Vector2d> dest;
  for (const json& u : track) {
    if (u.contains("instruction") && u["instruction"].is_object()) {
      if (const auto l = b.FindLandmark(u["instruction"].value("landmark", ""))) {
        dest = b.landmarks()[*l].position;
      }
    }
  }
  std::optional<std::pair<double, double>> last_fix;  // walked, error at the last fix
  for (size_t i = 0; i < n; ++i) {
    const json& u = track[i];
    const Eigen::Vector2d true_xy = Xy(truth[i]["position"]);
    const std::string state = u.value("state", "");
    const std::string source = u.contains("source") && u["source"].is_string() ? u["source"] : "";
    const double walked = truth[i]["distance_m"].get<double>();
    if (u["position"].is_array() && (state == "tracking" || state == "arrived")) {
      const double e = (Xy(u["position"]) - true_xy).norm();
      s.errors_m.push_back(e);
      if (source == "fix") {
        last_fix = {walked, e};
      } else if ((source == "vo" || source == "relocalized" || source == "steps") && last_fix) {
        const double since = walked - last_fix->first;
        if (since >= o.min_drift_walk_m) {
          s.drift_pct.push_back(100.0 * std::max(0.0, e - last_fix->second) / since);
        }
      }
    }
    if (u.contains("fix") && u["fix"].is_object()) {
      ++s.fix_attempts;
      const json& f = u["fix"];
      if (f.value("ok", false) && f.contains("position") && f["position"].is_array()) {
        const double e = (Xy(f["position"]) - true_xy).norm();
        s.fix_errors_m.push_back(e);
        if (e > o.false_fix_m) ++s.false_fixes;
      }
    }
    if (state == "arrived" && dest) {
      const double d = (true_xy - *dest).norm();
      if (d <= o.arrive_m && !s.arrived_at) {
        s.arrived_at = static_cast<int>(i);
        s.arrived = true;
      }
      if (d > o.false_arrive_m) ++s.arrived_while_far;
    }
  }
  s.placed = static_cast<int>(s.errors_m.size());
  if (reference) {
    for (const Instruction& ins : reference->instructions) {
      if (ins.action == "straight" || ins.action == "arrive") continue;
      const Eigen::Vector2d at = b.landmarks()[ins.at_landmark].position;
      for (size_t i = 0; i < n; ++i) {
        if ((Xy(truth[i]["position"]) - at).norm() > o.checkpoint_m) continue;
        TurnCheckpoint c;
        c.landmark = b.landmarks()[ins.at_landmark].id;
        c.expected = ins.action;
        c.frame = static_cast<int>(i);
        const json& shown = track[i]["instruction"];
        if (shown.is_object()) {
          c.shown = shown.value("action", "");
          c.shown_at = shown.value("landmark", "");
        }
        c.right = c.shown == c.expected && c.shown_at == c.landmark;
        s.checkpoints.push_back(c);
        break;
      }
    }
  }
  s.length_m = n ? truth[n - 1]["distance_m"].get<double>() : 0.0;
  return s;
}

namespace {

// Whether the people mask (16-bit labels, 0 = no person) has a person within `radius` px of px.
bool NearPerson(const cv::Mat& mask, const Eigen::Vector2d& px, int radius) {
  const cv::Rect around(static_cast<int>(std::lround(px.x())) - radius,
                        static_cast<int>(std::lround(px.y())) - radius, 2 * radius + 1,
                        2 * radius + 1);
  const cv::Rect inside = around & cv::Rect(0, 0, mask.cols, mask.rows);
  return !inside.empty() && cv::countNonZero(mask(inside)) > 0;
}

// The person label at px's pixel (0: none, or outside the mask).
int PersonAt(const cv::Mat& mask, const Eigen::Vector2d& px) {
  const int x = static_cast<int>(std::lround(px.x()));
  const int y = static_cast<int>(std::lround(px.y()));
  if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows) return 0;
  return mask.at<uint16_t>(y, x);
}

// Distance along the unit ray to person `label` of the truth line's `people` (where the
// simulator had them stand), if the ray meets one of their cut-outs.
std::optional<double> PersonHit(const json& truth_line, int label, const Eigen::Vector3d& origin,
                                const Eigen::Vector3d& d) {
  if (!truth_line.contains("people")) return std::nullopt;
  for (const json& person : truth_line["people"]) {
    if (person["label"].get<int>() != label) continue;
    std::optional<double> best;
    for (const sim::Surface& s :
         sim::PersonCutouts(Xy(person["position"]), Xy(person["direction"]),
                            person["height_m"].get<double>(), person["width_m"].get<double>())) {
      const auto t = RectangleHit(origin, d, s.origin, s.u_edge, s.v_edge);
      if (t && *t > 0.02 && (!best || *t < *best)) best = t;
    }
    return best;
  }
  return std::nullopt;
}

}  // namespace

SemanticScore ScoreSemantic(const Building& b, const Intrinsics& k, const std::vector<json>& truth,
                            const json& semantic_map, const std::filesystem::path& render_dir) {
  SemanticScore s;
  std::vector<double> distances;
  // Points come in the order they were made, so one mask at a time is read.
  std::string mask_path;
  cv::Mat mask;
  bool masks_readable = true;  // one that cannot be read leaves the count unset
  for (const json& p : semantic_map["points"]) {
    // The truth line nearest in time to the keyframe the point was made in (lines are in time
    // order).
    if (truth.empty()) break;
    const double t = p["t"].get<double>();
    const auto after = std::lower_bound(truth.begin(), truth.end(), t, [](const json& l, double v) {
      return l["t"].get<double>() < v;
    });
    const json* line = after == truth.end() ? &truth.back() : &*after;
    if (after != truth.begin() && after != truth.end() &&
        t - (*(after - 1))["t"].get<double>() <= (*after)["t"].get<double>() - t) {
      line = &*(after - 1);
    }
    const auto floor = b.FindFloor((*line)["floor"].get<std::string>());
    if (!floor) continue;
    const Rigid3d cam_from_floor = PoseOf(*line);
    const Eigen::Vector3d centre = CentreInFloor(cam_from_floor);
    const Eigen::Vector2d px = Xy(p["pixel"]);
    const Eigen::Vector3d ray_in_cam((px.x() - k.cx) / k.fx, (px.y() - k.cy) / k.fy, 1.0);
    const Eigen::Vector3d d = (cam_from_floor.rotation.transpose() * ray_in_cam).normalized();
    // The people mask: which person, if any, the pixel shows.
    std::optional<bool> on_person;
    int person = 0;
    if (!render_dir.empty() && line->contains("people_mask")) {
      const std::string path = (render_dir / (*line)["people_mask"].get<std::string>()).string();
      if (path != mask_path) {
        mask_path = path;
        mask = cv::imread(path, cv::IMREAD_UNCHANGED);
      }
      if (mask.type() == CV_16UC1) {
        on_person = NearPerson(mask, px, 2);
        person = PersonAt(mask, px);
      } else {
        masks_readable = false;
      }
    }
    auto hit = FirstHit(b, *floor, centre, d);
    if (person > 0) {
      const auto on = PersonHit(*line, person, centre, d);
      if (on && (!hit || *on < *hit)) hit = on;
    }
    if (!hit) continue;
    const Eigen::Vector3d at = centre + (*hit - 0.01) * d;
    const std::string want = AreaName(b, b.AreaAt(*floor, at.head<2>()));
    const std::string got = p["area"].is_string() ? p["area"].get<std::string>() : "-";
    ++s.points;
    s.right += want == got;
    ++s.confusion[want][got];
    distances.push_back((at - Xyz(p["position"])).norm());
    if (!on_person) continue;
    s.on_people = s.on_people.value_or(0) + *on_person;
    s.right_on_people += *on_person && want == got;
  }
  if (!masks_readable) s.on_people.reset();
  if (s.points) s.accuracy = static_cast<double>(s.right) / s.points;
  if (!distances.empty()) s.position_error_median_m = Percentile(distances, 0.5);
  return s;
}

std::optional<std::string> ReadJsonLines(const std::string& path, std::vector<json>& out) {
  std::ifstream in(path);
  if (!in) return "cannot read " + path;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    json j = json::parse(text, nullptr, false);
    if (j.is_discarded()) return path + ":" + std::to_string(line) + ": not JSON";
    out.push_back(std::move(j));
  }
  return std::nullopt;
}

}  // namespace camnav::tools
