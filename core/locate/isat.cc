#include "core/locate/isat.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/geometry/camera.h"
#include "core/geometry/polygon.h"
#include "core/locate/appearance.h"

namespace camnav {

IsatSolution IsatPlace(const Eigen::Matrix3d& cam_from_phone_r,
                       const Eigen::Vector3d& cam_from_phone_t, const Eigen::Vector3d& x1,
                       const Eigen::Vector3d& x2, const Eigen::Vector3d& camera_in_floor,
                       const Eigen::Vector3d& poi_in_floor,
                       const Eigen::Matrix3d& level_from_phone) {
  IsatSolution out;
  const Eigen::Vector3d rx1 = cam_from_phone_r * x1;
  const Eigen::Vector3d& t = cam_from_phone_t;
  // Eq. 4: s1 (R x1 x x2) = -(t x x2), and likewise s2 (x2 x R x1) = t x R x1.
  const Eigen::Vector3d a1 = rx1.cross(x2);
  const Eigen::Vector3d a2 = x2.cross(rx1);
  if (a1.squaredNorm() < 1e-18) {
    out.failure = "WEAK_GEOMETRY";
    out.message = "the rays to the POI from the phone and the camera are parallel";
    return out;
  }
  const double s1 = -a1.dot(t.cross(x2)) / a1.squaredNorm();
  const double s2 = a2.dot(t.cross(rx1)) / a2.squaredNorm();
  if (!(s1 > 0) || !(s2 > 0)) {
    out.failure = "WEAK_GEOMETRY";
    out.message = "the triangulated POI is behind one of the cameras";
    return out;
  }
  out.parallax_deg = DirectionAngleDeg(rx1, x2);
  const Eigen::Vector3d poi_in_phone = s1 * x1;
  const Eigen::Vector3d camera_in_phone = -cam_from_phone_r.transpose() * t;
  const double l = (poi_in_floor - camera_in_floor).norm();
  out.scale = l / (s2 * x2.norm());  // eq. 5, s2 as the length |O_s P|
  // Eqs. 6-7: drop the phone's y axis (vertical when the phone is upright).
  const Eigen::Vector3d sp = level_from_phone * (poi_in_phone - camera_in_phone);
  const Eigen::Vector2d v(sp.x(), sp.z());
  const Eigen::Vector2d bc = (poi_in_floor - camera_in_floor).head<2>();
  if (v.norm() < 1e-9 || bc.norm() < 1e-9) {
    out.failure = "WEAK_GEOMETRY";
    out.message = "the camera is straight above or below the POI";
    return out;
  }
  const double angle = IsatFloorRotation(v, bc);
  const Eigen::Matrix2d rf = Eigen::Rotation2Dd(angle).toRotationMatrix();
  // Eqs. 9-10: A = B + r R_f M_p (O_c - O_s), the vector from the camera to the phone.
  const Eigen::Vector3d sc = level_from_phone * -camera_in_phone;
  const Eigen::Vector2d a =
      camera_in_floor.head<2>() + out.scale * rf * Eigen::Vector2d(sc.x(), sc.z());
  // Height from the dropped axis (y points down in the phone's frame).
  out.position_in_floor = {a.x(), a.y(), camera_in_floor.z() - out.scale * sc.y()};
  const Eigen::Vector2d forward = rf * Eigen::Vector2d(0, 1);
  out.heading_rad = std::atan2(forward.y(), forward.x());
  out.ok = true;
  return out;
}

namespace {

// The pixel of the POI's centre in the camera frame: where the diagonals of a four-corner
// region cross (the centre of a projected rectangle), else the region's centroid.
Eigen::Vector2d RegionCentre(const Polygon2d& r) {
  if (r.size() == 4) {
    const Eigen::Vector2d d1 = r[2] - r[0], d2 = r[3] - r[1];
    const double den = d1.x() * d2.y() - d1.y() * d2.x();
    if (std::abs(den) > 1e-9) {
      const Eigen::Vector2d w = r[1] - r[0];
      const double s = (w.x() * d2.y() - w.y() * d2.x()) / den;
      return r[0] + s * d1;
    }
  }
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const auto& p : r) sum += p;
  return sum / static_cast<double>(r.size());
}

bool NearRegion(const Polygon2d& region, const Eigen::Vector2d& p, double margin_px) {
  if (PolygonContains(region, p)) return true;
  for (size_t i = 0; i < region.size(); ++i) {
    if (DistanceToSegment(region[i], region[(i + 1) % region.size()], p) <= margin_px) return true;
  }
  return false;
}

// The phone's pose at `position`, its levelled frame (x right, y down, z forward) facing
// `heading_rad`.
Rigid3d PhoneCamFromFloor(const Eigen::Vector3d& position, double heading_rad,
                          const Eigen::Matrix3d& level_from_phone) {
  const double c = std::cos(heading_rad), s = std::sin(heading_rad);
  Eigen::Matrix3d floor_from_cam;
  floor_from_cam.col(0) = Eigen::Vector3d(s, -c, 0);  // right of forward
  floor_from_cam.col(1) = Eigen::Vector3d(0, 0, -1);
  floor_from_cam.col(2) = Eigen::Vector3d(c, s, 0);
  const Eigen::Matrix3d r = (floor_from_cam * level_from_phone).transpose();
  return {r, -r * position};
}

// One relative pose hypothesis (cam_from_phone) with its inliers among all matches.
struct Hypothesis {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::UnitZ();
  int inliers = 0;
  Eigen::Matrix<double, 5, 5> covariance = Eigen::Matrix<double, 5, 5>::Zero();
};

// Refines `h` on the matches its epipolar geometry explains (twice, re-selecting) and counts them.
void Settle(const std::vector<Eigen::Vector3d>& x1, const std::vector<Eigen::Vector3d>& x2,
            double threshold, Hypothesis& h) {
  std::vector<Eigen::Vector3d> in1, in2;
  for (int round = 0; round < 3; ++round) {
    in1.clear();
    in2.clear();
    const Eigen::Matrix3d e = Skew(h.translation) * h.rotation;
    for (size_t i = 0; i < x1.size(); ++i) {
      if (std::abs(SampsonDistance(e, x1[i], x2[i])) < threshold) {
        in1.push_back(x1[i]);
        in2.push_back(x2[i]);
      }
    }
    if (round == 2 || in1.size() < 6) break;
    RefineRelativePose(in1, in2, h.rotation, h.translation);
  }
  h.inliers = static_cast<int>(in1.size());
  h.covariance = RelativePoseCovariance(in1, in2, h.rotation, h.translation);
}

// The relative poses a plane explains (iSAT's POI is mostly one): the decompositions of the
// homography, phone_from_cam in normalised coordinates, that keep the plane in front of both.
std::vector<Hypothesis> PlaneHypotheses(const cv::Mat& cam_to_phone, const Intrinsics& phone_k,
                                        const Intrinsics& cam_k) {
  std::vector<Hypothesis> out;
  Eigen::Matrix3d h;
  cv::cv2eigen(cam_to_phone, h);
  const Eigen::Matrix3d hn = phone_k.K().inverse() * h * cam_k.K();
  cv::Mat hn_cv;
  cv::eigen2cv(hn, hn_cv);
  std::vector<cv::Mat> rotations, translations, normals;
  cv::decomposeHomographyMat(hn_cv, cv::Mat::eye(3, 3, CV_64F), rotations, translations, normals);
  for (size_t i = 0; i < rotations.size(); ++i) {
    Eigen::Matrix3d r;  // phone_from_cam
    Eigen::Vector3d t, n;
    cv::cv2eigen(rotations[i], r);
    cv::cv2eigen(translations[i], t);
    cv::cv2eigen(normals[i], n);
    // The plane n.x = d (d > 0) seen by the camera must face it: points on it have z > 0, so
    // n.z > 0 at the image centre.
    if (n.z() <= 0 || t.norm() < 1e-9) continue;
    Hypothesis hyp;
    hyp.rotation = r.transpose();
    hyp.translation = (-(r.transpose() * t)).normalized();
    out.push_back(hyp);
  }
  return out;
}

// Whether a person could hold a phone at `a`: at a phone's height, inside an area of the floor,
// with no wall between it and the POI it sees.
std::optional<std::string> Implausible(const Building& b, const Poi& poi, const Eigen::Vector3d& a,
                                       const IsatOptions& options) {
  if (a.z() < options.min_phone_height_m || a.z() > options.max_phone_height_m) {
    return "at " + std::to_string(a.z()) + " m above the floor";
  }
  if (!b.AreaAt(poi.floor, a.head<2>())) return "outside every area of the floor";
  const Eigen::Vector2d c = poi.position_in_floor.head<2>();
  const Eigen::Vector2d towards = (a.head<2>() - c).normalized();
  if (b.WallBetween(poi.floor, a.head<2>(), c + 0.2 * towards)) return "behind a wall";
  return std::nullopt;
}

Fix EvaluatePoi(const Building& b, const CameraFrameFeatures& frame, size_t poi_index,
                const PoiView& view, const Intrinsics& k, const cv::Mat& phone_image,
                const std::vector<Eigen::Vector2d>& phone_px,
                const std::vector<Eigen::Vector2d>& cam_px, const std::vector<Eigen::Vector3d>& x1,
                const std::vector<Eigen::Vector3d>& x2, const RelativePose& rel, double threshold,
                const Eigen::Matrix3d& level_from_phone, const LocateOptions& options) {
  const Camera& cam = b.cameras()[frame.camera];
  const Poi& poi = b.pois()[poi_index];
  const IsatOptions& o = options.isat;
  Fix f = FailedFix("isat", "NO_POI_MATCH", "");
  f.camera = frame.camera;
  f.poi = poi_index;
  f.floor = poi.floor;
  f.inliers = rel.inliers;
  f.median_reprojection_px = rel.median_error_px;
  const std::string what = poi.id + " seen by " + cam.id;
  // POI detection: the relative pose's inliers in the POI's region.
  std::vector<cv::Point2f> from_cam, to_phone;
  for (size_t i = 0; i < cam_px.size(); ++i) {
    if (!rel.inlier_mask[i] || !NearRegion(view.region_px, cam_px[i], 4.0)) continue;
    from_cam.emplace_back(static_cast<float>(cam_px[i].x()), static_cast<float>(cam_px[i].y()));
    to_phone.emplace_back(static_cast<float>(phone_px[i].x()), static_cast<float>(phone_px[i].y()));
  }
  if (static_cast<int>(from_cam.size()) < o.min_poi_matches) {
    f.message = std::to_string(from_cam.size()) + " matches on " + what + ", at least " +
                std::to_string(o.min_poi_matches) + " needed";
    return f;
  }
  cv::Mat h_mask;
  const cv::Mat h = cv::findHomography(from_cam, to_phone, cv::RANSAC, o.homography_px, h_mask);
  const int h_inliers = h.empty() ? 0 : cv::countNonZero(h_mask);
  if (h_inliers < o.min_poi_matches) {
    f.failure = "TOO_FEW_INLIERS";
    f.message = std::to_string(h_inliers) + " of the matches on " + what +
                " lie on one plane, at least " + std::to_string(o.min_poi_matches) + " needed";
    return f;
  }
  // The homography's residual at its inliers: how well p1 is known.
  std::vector<cv::Point2f> mapped;
  cv::perspectiveTransform(from_cam, mapped, h);
  double sum2 = 0;
  for (size_t i = 0; i < mapped.size(); ++i) {
    if (!h_mask.at<uint8_t>(static_cast<int>(i))) continue;
    const cv::Point2f d = mapped[i] - to_phone[i];
    sum2 += static_cast<double>(d.dot(d));
  }
  const double sigma_p1 = std::sqrt(sum2 / h_inliers) * std::sqrt(4.0 / h_inliers);
  const Eigen::Vector2d p2 = RegionCentre(view.region_px);
  std::vector<cv::Point2f> centre{
      cv::Point2f(static_cast<float>(p2.x()), static_cast<float>(p2.y()))},
      centre_phone;
  cv::perspectiveTransform(centre, centre_phone, h);
  const Eigen::Vector2d p1(centre_phone[0].x, centre_phone[0].y);
  const Eigen::Vector3d ray2 = RayThroughPixel(cam.intrinsics, p2);
  // Hypotheses: the essential matrix's pose and, when the matches are mostly the POI's plane
  // (where the essential matrix is ambiguous), the homography's.
  std::vector<Hypothesis> hypotheses(1);
  hypotheses[0].rotation = rel.rotation;
  hypotheses[0].translation = rel.translation;
  hypotheses[0].inliers = rel.inliers;
  hypotheses[0].covariance = rel.covariance;
  if (h_inliers >= o.planar_share * rel.inliers) {
    for (Hypothesis hyp : PlaneHypotheses(h, k, cam.intrinsics)) {
      Settle(x1, x2, threshold, hyp);
      hypotheses.push_back(hyp);
    }
  }
  struct Scored {
    const Hypothesis* hyp;
    IsatSolution solution;
  };
  std::vector<Scored> plausible;
  std::string why_not;
  for (const Hypothesis& hyp : hypotheses) {
    const IsatSolution s =
        IsatPlace(hyp.rotation, hyp.translation, RayThroughPixel(k, p1), ray2,
                  cam.position_in_floor, poi.position_in_floor, level_from_phone);
    if (!s.ok) {
      if (why_not.empty()) why_not = s.message;
      continue;
    }
    if (const auto bad = Implausible(b, poi, s.position_in_floor, o)) {
      if (why_not.empty()) why_not = "the solution places the phone " + *bad;
      continue;
    }
    plausible.push_back({&hyp, s});
  }
  if (plausible.empty()) {
    f.failure = "WEAK_GEOMETRY";
    f.message = what + ": " + why_not;
    return f;
  }
  std::sort(plausible.begin(), plausible.end(),
            [](const Scored& x, const Scored& y) { return x.hyp->inliers > y.hyp->inliers; });
  for (size_t i = 1; i < plausible.size(); ++i) {
    const double apart =
        (plausible[i].solution.position_in_floor - plausible[0].solution.position_in_floor).norm();
    if (plausible[i].hyp->inliers >= o.ambiguity_ratio * plausible[0].hyp->inliers &&
        apart > o.ambiguity_m) {
      f.failure = "WEAK_GEOMETRY";
      f.message = what + ": the matches fit two places " + std::to_string(apart) +
                  " m apart equally well (a flat POI and little else in common)";
      return f;
    }
  }
  const Hypothesis& chosen = *plausible[0].hyp;
  const IsatSolution& s = plausible[0].solution;
  f.inliers = chosen.inliers;
  // First-order covariance of the position from the relative pose's and p1's.
  auto solve = [&](const Eigen::Matrix<double, 7, 1>& d) {
    Eigen::Matrix3d r;
    Eigen::Vector3d t;
    PerturbRelativePose(chosen.rotation, chosen.translation, d.head<5>(), r, t);
    return IsatPlace(r, t, RayThroughPixel(k, p1 + d.tail<2>()), ray2, cam.position_in_floor,
                     poi.position_in_floor, level_from_phone);
  };
  Eigen::Matrix<double, 7, 7> cov_in = Eigen::Matrix<double, 7, 7>::Zero();
  cov_in.topLeftCorner<5, 5>() = chosen.covariance;
  cov_in(5, 5) = cov_in(6, 6) = sigma_p1 * sigma_p1;
  Eigen::Matrix<double, 3, 7> jac;
  for (int c = 0; c < 7; ++c) {
    Eigen::Matrix<double, 7, 1> d = Eigen::Matrix<double, 7, 1>::Zero();
    const double step = c < 5 ? 1e-6 : 1e-3;
    d[c] = step;
    const IsatSolution plus = solve(d);
    d[c] = -step;
    const IsatSolution minus = solve(d);
    jac.col(c) =
        plus.ok && minus.ok
            ? Eigen::Vector3d((plus.position_in_floor - minus.position_in_floor) / (2 * step))
            : Eigen::Vector3d::Constant(1e6);
  }
  f.position_covariance = jac * cov_in * jac.transpose();
  f.position_in_floor = s.position_in_floor;
  f.heading_deg = s.heading_rad * 180.0 / M_PI;
  f.cam_from_floor = PhoneCamFromFloor(s.position_in_floor, s.heading_rad, level_from_phone);
  f.area = b.AreaAt(poi.floor, s.position_in_floor.head<2>());
  const double sigma = std::sqrt(std::max(0.0, f.position_covariance.trace()));
  if (s.parallax_deg < o.min_parallax_deg) {
    f.failure = "WEAK_GEOMETRY";
    f.message = what + ": the phone and the camera see the POI from almost the same direction (" +
                std::to_string(s.parallax_deg) + " deg apart)";
    return f;
  }
  if (!std::isfinite(sigma) || sigma > options.max_position_sigma_m) {
    f.failure = "WEAK_GEOMETRY";
    f.message = what + ": position uncertain by " + std::to_string(sigma) + " m (1 sigma)";
    return f;
  }
  std::vector<cv::Point2f> region;
  for (const auto& q : view.region_px) {
    region.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  }
  f.appearance_ncc = WarpedNcc(frame.grey, h, region, phone_image);
  if (f.appearance_ncc < options.min_appearance_ncc) {
    f.failure = "APPEARANCE_MISMATCH";
    f.message = "what the phone sees does not look like " + what + " (NCC " +
                std::to_string(f.appearance_ncc) + ")";
    return f;
  }
  f.ok = true;
  f.failure.clear();
  return f;
}

}  // namespace

Eigen::Matrix3d LevelFromPhone(const Eigen::Vector3d& gravity_in_phone) {
  const Eigen::Vector3d down = gravity_in_phone.normalized();
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ() - down.z() * down;
  // Looking straight down or up: any horizontal direction will do.
  if (forward.norm() < 1e-6) forward = Eigen::Vector3d::UnitX() - down.x() * down;
  forward.normalize();
  Eigen::Matrix3d level_from_phone;
  level_from_phone.row(0) = down.cross(forward).transpose();
  level_from_phone.row(1) = down.transpose();
  level_from_phone.row(2) = forward.transpose();
  return level_from_phone;
}

double IsatFloorRotation(const Eigen::Vector2d& v, const Eigen::Vector2d& bc) {
  return std::atan2(v.x() * bc.y() - v.y() * bc.x(), v.dot(bc));
}

Fix LocateIsat(const Building& b, const cv::Mat& phone_image, const Features& phone,
               const Intrinsics& k, const FrameRefs& frames,
               const std::optional<Eigen::Vector3d>& gravity_in_phone,
               const LocateOptions& options) {
  if (const auto bad = options.Check()) return FailedFix("isat", "BAD_INPUT", *bad);
  if (const auto bad = CheckGravity(gravity_in_phone)) return FailedFix("isat", "BAD_INPUT", *bad);
  const Eigen::Matrix3d level_from_phone =
      gravity_in_phone ? LevelFromPhone(*gravity_in_phone) : Eigen::Matrix3d::Identity();
  std::optional<Fix> best;
  Fix failure = FailedFix("isat", "NO_POI_MATCH", "no camera frame shows a POI");
  auto keep_failure = [&failure](Fix f) {
    if (ExplainsBetter(f, failure)) failure = std::move(f);
  };
  StageTimes stages;
  Lap lap;
  for (const CameraFrameFeatures* frame_ref : frames) {
    const CameraFrameFeatures& frame = *frame_ref;
    const Camera& cam = b.cameras()[frame.camera];
    if (frame.features.size() == 0) continue;
    lap();
    const auto matches = MatchFeatures(phone, frame.features, options.matching);
    stages.match_ms += lap();
    std::vector<Eigen::Vector2d> phone_px, cam_px;
    for (const Match& m : matches) {
      const auto& p = phone.keypoints[static_cast<size_t>(m.query)].pt;
      const auto& c = frame.features.keypoints[static_cast<size_t>(m.train)].pt;
      phone_px.emplace_back(p.x, p.y);
      cam_px.emplace_back(c.x, c.y);
    }
    const RelativePose rel =
        EstimateRelativePose(phone_px, k, cam_px, cam.intrinsics, options.isat.pose);
    if (!rel.ok) {
      Fix f =
          FailedFix("isat", rel.failure == "TOO_FEW_MATCHES" ? "NO_POI_MATCH" : "TOO_FEW_INLIERS",
                    "camera " + cam.id + ": " + rel.message);
      f.matches = static_cast<int>(matches.size());
      keep_failure(std::move(f));
      continue;
    }
    std::vector<Eigen::Vector3d> x1, x2;
    for (size_t i = 0; i < phone_px.size(); ++i) {
      x1.push_back(RayThroughPixel(k, phone_px[i]));
      x2.push_back(RayThroughPixel(cam.intrinsics, cam_px[i]));
    }
    const double focal = 0.25 * (k.fx + k.fy + cam.intrinsics.fx + cam.intrinsics.fy);
    const double threshold = options.isat.pose.ransac_threshold_px / focal;
    for (size_t p = 0; p < b.pois().size(); ++p) {
      const Poi& poi = b.pois()[p];
      for (const PoiView& view : poi.views) {
        if (view.camera != frame.camera) continue;
        Fix f = EvaluatePoi(b, frame, p, view, k, phone_image, phone_px, cam_px, x1, x2, rel,
                            threshold, level_from_phone, options);
        f.matches = static_cast<int>(matches.size());
        if (!f.ok) {
          keep_failure(std::move(f));
          continue;
        }
        if (!best || f.inliers > best->inliers) best = std::move(f);
      }
    }
    stages.pose_ms += lap();
  }
  Fix out = best ? *best : failure;
  out.stages = stages;
  return out;
}

}  // namespace camnav
