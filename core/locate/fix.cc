#include "core/locate/fix.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace camnav {

std::optional<std::string> IsatOptions::Check() const {
  if (auto bad = pose.Check()) return "pose: " + *bad;
  if (min_poi_matches < 4) return "min_poi_matches must be >= 4";
  if (!(homography_px > 0)) return "homography_px must be > 0";
  if (!(min_parallax_deg >= 0 && min_parallax_deg < 90)) {
    return "min_parallax_deg must be in [0, 90)";
  }
  if (!(planar_share > 0 && planar_share <= 1)) return "planar_share must be in (0, 1]";
  if (!(min_phone_height_m < max_phone_height_m)) {
    return "min_phone_height_m must be below max_phone_height_m";
  }
  if (!(ambiguity_m > 0)) return "ambiguity_m must be > 0";
  if (!(ambiguity_ratio > 0 && ambiguity_ratio <= 1)) return "ambiguity_ratio must be in (0, 1]";
  return std::nullopt;
}

std::optional<std::string> LocateOptions::Check() const {
  if (auto bad = phone_features.Check()) return "phone_features: " + *bad;
  if (auto bad = camera_features.Check()) return "camera_features: " + *bad;
  if (auto bad = matching.Check()) return "matching: " + *bad;
  if (auto bad = isat.Check()) return "isat: " + *bad;
  if (auto bad = refine.Check()) return "refine: " + *bad;
  if (!(align_max_shift_px > 0)) return "align_max_shift_px must be > 0";
  if (max_cameras < 1) return "max_cameras must be >= 1";
  if (align_iterations < 1) return "align_iterations must be >= 1";
  if (min_inliers < 6) return "min_inliers must be >= 6";
  if (!(ransac_reprojection_px > 0)) return "ransac_reprojection_px must be > 0";
  if (ransac_iterations < 10) return "ransac_iterations must be >= 10";
  if (!(max_median_reprojection_px > 0)) return "max_median_reprojection_px must be > 0";
  if (!(max_position_sigma_m > 0)) return "max_position_sigma_m must be > 0";
  if (!(min_appearance_ncc >= -1 && min_appearance_ncc <= 1)) {
    return "min_appearance_ncc must be in [-1, 1]";
  }
  return std::nullopt;
}

double HeadingDeg(const Rigid3d& cam_from_floor) {
  const Eigen::Vector3d forward = cam_from_floor.rotation.row(2).transpose();
  return std::atan2(forward.y(), forward.x()) * 180.0 / M_PI;
}

std::optional<std::string> CheckGravity(const std::optional<Eigen::Vector3d>& g) {
  if (!g) return std::nullopt;
  if (!g->allFinite()) return "gravity must be three finite numbers";
  const double n = g->norm();
  if (n < 4.9 || n > 14.7) {
    return "gravity must be about 9.8 m/s^2 long, not " + std::to_string(n);
  }
  return std::nullopt;
}

std::optional<std::string> CheckAttitude(const std::optional<Eigen::Vector4d>& q) {
  if (!q) return std::nullopt;
  if (!q->allFinite()) return "attitude must be four finite numbers";
  const double n = q->norm();
  if (n < 0.9 || n > 1.1) {
    return "attitude must be a unit quaternion [w, x, y, z], not of length " + std::to_string(n);
  }
  return std::nullopt;
}

namespace {
int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

Lap::Lap() : last_ns_(NowNs()) {}

double Lap::operator()() {
  const int64_t now = NowNs();
  const double ms = static_cast<double>(now - last_ns_) / 1e6;
  last_ns_ = now;
  return ms;
}

StageTimes& StageTimes::operator+=(const StageTimes& other) {
  match_ms += other.match_ms;
  pose_ms += other.pose_ms;
  align_ms += other.align_ms;
  check_ms += other.check_ms;
  return *this;
}

bool ExplainsBetter(const Fix& candidate, const Fix& current) {
  static const std::vector<std::string> order = {"NO_POI_MATCH", "TOO_FEW_INLIERS", "WEAK_GEOMETRY",
                                                 "APPEARANCE_MISMATCH"};
  const auto a = std::find(order.begin(), order.end(), candidate.failure);
  const auto b = std::find(order.begin(), order.end(), current.failure);
  return a > b || (a == b && candidate.matches > current.matches);
}

std::optional<std::string> Implausible(const Building& b, const Fix& fix) {
  const Eigen::Vector2d at = fix.position_in_floor.head<2>();
  const std::string where =
      "the phone would stand at (" + std::to_string(at.x()) + ", " + std::to_string(at.y()) + ")";
  if (const auto bounds = b.FloorBounds(fix.floor)) {
    constexpr double kMarginM = 0.5;
    if ((at.array() < bounds->first.array() - kMarginM).any() ||
        (at.array() > bounds->second.array() + kMarginM).any()) {
      return where + ", outside floor " + b.floors()[fix.floor].id;
    }
  }
  if (fix.poi && b.pois()[*fix.poi].floor == fix.floor) {
    const Poi& poi = b.pois()[*fix.poi];
    // Signs hang on walls: look at a point a little in front of the POI (along its plane's
    // normal), or a little short of it without a plane.
    constexpr double kOffWallM = 0.2;
    Eigen::Vector2d target = poi.position_in_floor.head<2>();
    if (poi.plane && poi.plane->normal_in_floor.head<2>().norm() > 0.5) {
      target += kOffWallM * poi.plane->normal_in_floor.head<2>().normalized();
    } else if ((target - at).norm() > kOffWallM) {
      target -= kOffWallM * (target - at).normalized();
    }
    if (b.WallBetween(fix.floor, at, target)) return where + ", behind a wall from " + poi.id;
  }
  return std::nullopt;
}

Fix FailedFix(const std::string& method, const std::string& failure, const std::string& message) {
  Fix fix;
  fix.method = method;
  fix.failure = failure;
  fix.message = message;
  return fix;
}

}  // namespace camnav
