#include "core/locate/anchor.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "core/geometry/camera.h"
#include "core/geometry/median.h"
#include "core/geometry/rigid3.h"
#include "core/locate/appearance.h"
#include "core/locate/pose_refine.h"

namespace camnav {
namespace {

// Intersects the ray of `pixel` from camera `cam` with the POI's plane; empty when parallel,
// behind the camera, or outside the POI's rectangle (with a 10 % margin).
std::optional<Eigen::Vector3d> PointOnPoi(const Camera& cam, const Poi& poi,
                                          const Eigen::Vector2d& pixel) {
  const Rigid3d floor_from_cam = cam.cam_from_floor->Inverse();
  const Eigen::Vector3d ray = floor_from_cam.rotation * RayThroughPixel(cam.intrinsics, pixel);
  const Eigen::Vector3d& n = poi.plane->normal_in_floor;
  const double denom = n.dot(ray);
  if (std::abs(denom) < 1e-9) return std::nullopt;
  const double lambda = n.dot(poi.position_in_floor - cam.position_in_floor) / denom;
  if (lambda <= 0) return std::nullopt;
  const Eigen::Vector3d p = cam.position_in_floor + lambda * ray;
  const Eigen::Vector3d right = poi.plane->up_in_floor.cross(n);
  const Eigen::Vector3d d = p - poi.position_in_floor;
  if (std::abs(d.dot(right)) > 0.55 * poi.plane->width_m ||
      std::abs(d.dot(poi.plane->up_in_floor)) > 0.55 * poi.plane->height_m) {
    return std::nullopt;
  }
  return p;
}

// The POI's corners in the camera's frame and in the phone's at pose `cam_from_floor`.
bool PoiCorners(const Building& b, const PoiAnchors& anchors, const Intrinsics& k,
                const Rigid3d& cam_from_floor, std::vector<cv::Point2f>& in_camera,
                std::vector<cv::Point2f>& in_phone) {
  const Poi& poi = b.pois()[anchors.poi];
  const Camera& cam = b.cameras()[anchors.camera];
  if (!poi.plane || !cam.cam_from_floor) return false;
  for (const auto& corner : poi.plane->Corners(poi.position_in_floor)) {
    const auto a = ProjectToPixel(cam.intrinsics, *cam.cam_from_floor * corner);
    const auto p = ProjectToPixel(k, cam_from_floor * corner);
    if (!a || !p) return false;
    in_camera.emplace_back(static_cast<float>(a->x()), static_cast<float>(a->y()));
    in_phone.emplace_back(static_cast<float>(p->x()), static_cast<float>(p->y()));
  }
  return true;
}

// Correspondences from aligning the POI's whole region (AlignWarped): a grid of points on the
// POI's rectangle and where the refined homography puts them in the phone frame. Empty when the
// alignment fails.
std::vector<std::pair<Eigen::Vector3d, Eigen::Vector2d>> AlignedPoints(
    const Building& b, const PoiAnchors& anchors, const cv::Mat& phone_image, const Intrinsics& k,
    const Rigid3d& cam_from_floor, const LocateOptions& options) {
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector2d>> out;
  std::vector<cv::Point2f> in_camera, in_phone;
  if (!PoiCorners(b, anchors, k, cam_from_floor, in_camera, in_phone)) return out;
  const auto h =
      AlignWarped(anchors.frame, cv::getPerspectiveTransform(in_camera, in_phone), in_camera,
                  phone_image, options.align_max_shift_px, options.align_iterations);
  if (!h) return out;
  const Poi& poi = b.pois()[anchors.poi];
  const Camera& cam = b.cameras()[anchors.camera];
  const Eigen::Vector3d right = poi.plane->up_in_floor.cross(poi.plane->normal_in_floor);
  constexpr int kGrid = 8;
  std::vector<cv::Point2f> cam_px;
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      const double u = (i + 0.5) / kGrid - 0.5, v = (j + 0.5) / kGrid - 0.5;
      const Eigen::Vector3d x = poi.position_in_floor + u * poi.plane->width_m * right +
                                v * poi.plane->height_m * poi.plane->up_in_floor;
      const auto p = ProjectToPixel(cam.intrinsics, *cam.cam_from_floor * x);
      if (!p) continue;
      points.push_back(x);
      cam_px.emplace_back(static_cast<float>(p->x()), static_cast<float>(p->y()));
    }
  }
  if (points.empty()) return out;
  std::vector<cv::Point2f> phone_px;
  cv::perspectiveTransform(cam_px, phone_px, *h);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d q(phone_px[i].x, phone_px[i].y);
    if (k.Contains(q)) out.emplace_back(points[i], q);
  }
  return out;
}

// Re-solves the pose on the aligned POI regions of the anchors with enough inliers; keeps it
// when the feature inliers still agree with it.
void AlignToPois(const Building& b, const cv::Mat& phone_image, const Intrinsics& k,
                 const std::vector<PoiAnchors>& anchors, const std::map<size_t, int>& per_anchor,
                 const std::vector<Eigen::Vector3d>& feature_points,
                 const std::vector<Eigen::Vector2d>& feature_pixels,
                 const std::optional<Eigen::Vector3d>& gravity, const LocateOptions& options,
                 Fix& fix) {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  for (const auto& [a, count] : per_anchor) {
    if (count < options.min_inliers) continue;
    for (const auto& [x, q] :
         AlignedPoints(b, anchors[a], phone_image, k, fix.cam_from_floor, options)) {
      points.push_back(x);
      pixels.push_back(q);
    }
  }
  if (points.size() < 8) return;
  const RefinedPose aligned =
      RefinePose(points, pixels, k, fix.cam_from_floor, gravity, options.refine);
  std::vector<double> errors;
  for (size_t i = 0; i < feature_points.size(); ++i) {
    const auto p = ProjectToPixel(k, aligned.cam_from_floor * feature_points[i]);
    errors.push_back(p ? (*p - feature_pixels[i]).norm() : 1e9);
  }
  const double median = Median(std::move(errors));
  if (median > 1.5 * fix.median_reprojection_px + 0.5) return;
  fix.cam_from_floor = aligned.cam_from_floor;
  fix.position_in_floor = aligned.position_in_floor;
}

// Features of the POI seen by a virtual camera `yaw_deg` to the side of its normal (the camera
// frame warped through the POI's plane), appended to `anchors` with their 3-D points.
void AddTiltedView(const Camera& cam, const Poi& poi, const cv::Mat& grey,
                   const FeatureOptions& options, double yaw_deg, PoiAnchors& anchors) {
  const PoiPlane& plane = *poi.plane;
  // A virtual camera 1.5 POI widths away, looking at the POI's centre.
  const Eigen::Vector3d right = plane.up_in_floor.cross(plane.normal_in_floor);
  const double yaw = yaw_deg * M_PI / 180.0;
  const Eigen::Vector3d dir = std::cos(yaw) * plane.normal_in_floor + std::sin(yaw) * right;
  const double distance = 1.5 * std::max(plane.width_m, plane.height_m);
  Camera virtual_cam;
  virtual_cam.intrinsics = Intrinsics::FromFieldOfView(640, 480, 60);
  virtual_cam.position_in_floor = poi.position_in_floor + distance * dir;
  const Eigen::Vector3d forward = -dir;
  const Eigen::Vector3d x = forward.cross(plane.up_in_floor).normalized();
  const Eigen::Vector3d y = forward.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = forward.transpose();
  virtual_cam.cam_from_floor = CamFromFloor(r, virtual_cam.position_in_floor);
  std::vector<cv::Point2f> in_camera, in_virtual;
  for (const auto& corner : plane.Corners(poi.position_in_floor)) {
    const auto a = ProjectToPixel(cam.intrinsics, *cam.cam_from_floor * corner);
    const auto v = ProjectToPixel(virtual_cam.intrinsics, *virtual_cam.cam_from_floor * corner);
    if (!a || !v) return;
    in_camera.emplace_back(static_cast<float>(a->x()), static_cast<float>(a->y()));
    in_virtual.emplace_back(static_cast<float>(v->x()), static_cast<float>(v->y()));
  }
  cv::Mat view;
  cv::warpPerspective(grey, view, cv::getPerspectiveTransform(in_camera, in_virtual),
                      cv::Size(virtual_cam.intrinsics.width, virtual_cam.intrinsics.height));
  cv::Mat mask = cv::Mat::zeros(view.size(), CV_8UC1);
  std::vector<cv::Point> quad;
  for (const auto& q : in_virtual) quad.emplace_back(cvRound(q.x), cvRound(q.y));
  cv::fillConvexPoly(mask, quad, cv::Scalar(255));
  const Features f = ExtractFeatures(view, options, mask);
  std::vector<size_t> keep;
  for (size_t i = 0; i < f.size(); ++i) {
    const cv::Point2f& pt = f.keypoints[i].pt;
    if (auto p3 = PointOnPoi(virtual_cam, poi, Eigen::Vector2d(pt.x, pt.y))) {
      anchors.points_in_floor.push_back(*p3);
      keep.push_back(i);
    }
  }
  if (keep.empty()) return;
  const Features kept = SelectRows(f, keep);
  anchors.features.keypoints.insert(anchors.features.keypoints.end(), kept.keypoints.begin(),
                                    kept.keypoints.end());
  cv::vconcat(anchors.features.descriptors, kept.descriptors, anchors.features.descriptors);
}

}  // namespace

std::vector<PoiAnchors> BuildPoiAnchors(const Building& b, size_t camera, const cv::Mat& frame,
                                        const FeatureOptions& options,
                                        const std::vector<double>& tilts_deg) {
  std::vector<PoiAnchors> out;
  const Camera& cam = b.cameras()[camera];
  if (!cam.cam_from_floor || frame.empty()) return out;
  cv::Mat grey = frame;
  if (frame.channels() == 3) cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  FeatureOptions region = options;
  region.grid_cols = region.grid_rows = 3;
  for (size_t p = 0; p < b.pois().size(); ++p) {
    const Poi& poi = b.pois()[p];
    if (!poi.plane) continue;
    for (const PoiView& view : poi.views) {
      if (view.camera != camera) continue;
      std::vector<cv::Point> polygon;
      for (const auto& q : view.region_px) {
        polygon.emplace_back(static_cast<int>(std::lround(q.x())),
                             static_cast<int>(std::lround(q.y())));
      }
      cv::Mat mask = cv::Mat::zeros(grey.size(), CV_8UC1);
      cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255));
      // Grow the region a little: admins draw it tight, and features need their neighbourhood.
      cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9)));
      const Features f = ExtractFeatures(grey, region, mask);
      std::vector<size_t> keep;
      std::vector<Eigen::Vector3d> points;
      for (size_t i = 0; i < f.size(); ++i) {
        const cv::Point2f& pt = f.keypoints[i].pt;
        if (auto x = PointOnPoi(cam, poi, Eigen::Vector2d(pt.x, pt.y))) {
          points.push_back(*x);
          keep.push_back(i);
        }
      }
      if (keep.empty()) continue;
      PoiAnchors anchors;
      anchors.camera = camera;
      anchors.poi = p;
      anchors.features = SelectRows(f, keep);
      anchors.points_in_floor = std::move(points);
      anchors.frame = grey;
      // Views of the POI from steep angles, synthesised from the camera's through the POI's
      // plane: a phone far to one side sees the POI foreshortened in a way no feature
      // descriptor of the camera's view survives.
      FeatureOptions tilted = region;
      tilted.max_features = std::min(region.max_features, 600);
      for (double yaw : tilts_deg) AddTiltedView(cam, poi, grey, tilted, yaw, anchors);
      out.push_back(std::move(anchors));
    }
  }
  return out;
}

double PoiAppearanceNcc(const Building& b, const PoiAnchors& anchors, const cv::Mat& phone_image,
                        const Intrinsics& k, const Rigid3d& cam_from_floor) {
  std::vector<cv::Point2f> in_camera, in_phone;
  if (anchors.frame.empty() || phone_image.empty() ||
      !PoiCorners(b, anchors, k, cam_from_floor, in_camera, in_phone)) {
    return -1;
  }
  return WarpedNcc(anchors.frame, cv::getPerspectiveTransform(in_camera, in_phone), in_camera,
                   phone_image);
}

Fix LocateAnchor(const Building& b, const cv::Mat& phone_image, const Features& phone,
                 const Intrinsics& k, const std::vector<PoiAnchors>& anchors,
                 const std::optional<Eigen::Vector3d>& gravity_in_phone,
                 const LocateOptions& options) {
  if (const auto bad = options.Check()) return FailedFix("anchor", "BAD_INPUT", *bad);
  Fix fix;
  fix.method = "anchor";
  Lap lap;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  std::vector<std::pair<size_t, size_t>> source;  // (anchors index, camera) per correspondence
  for (size_t a = 0; a < anchors.size(); ++a) {
    for (const Match& m : MatchFeatures(phone, anchors[a].features, options.matching)) {
      const auto& x = anchors[a].points_in_floor[static_cast<size_t>(m.train)];
      object.emplace_back(x.x(), x.y(), x.z());
      const auto& pt = phone.keypoints[static_cast<size_t>(m.query)].pt;
      image.emplace_back(pt.x, pt.y);
      source.emplace_back(a, anchors[a].camera);
    }
  }
  fix.matches = static_cast<int>(object.size());
  fix.stages.match_ms = lap();
  if (fix.matches < options.min_inliers) {
    fix.failure = "NO_POI_MATCH";
    fix.message = std::to_string(fix.matches) + " matches with the cameras' POIs, at least " +
                  std::to_string(options.min_inliers) + " needed";
    return fix;
  }
  cv::Mat camera_matrix;
  cv::eigen2cv(k.K(), camera_matrix);
  const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(k.distortion.data()));
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  // SQPnP asserts on a degenerate minimal sample (points that nearly coincide, e.g. matches
  // piled on one anchor): such a frame is retried with EPnP, and refused if that fails too.
  bool solved = false;
  for (const int method : {cv::SOLVEPNP_SQPNP, cv::SOLVEPNP_EPNP}) {
    try {
      inliers.clear();
      solved = cv::solvePnPRansac(
          object, image, camera_matrix, dist, rvec, tvec, false, options.ransac_iterations,
          static_cast<float>(options.ransac_reprojection_px), 0.999, inliers, method);
      break;
    } catch (const cv::Exception&) {
      solved = false;
    }
  }
  if (!solved || static_cast<int>(inliers.size()) < options.min_inliers) {
    fix.failure = "TOO_FEW_INLIERS";
    fix.message = std::to_string(inliers.size()) + " of " + std::to_string(fix.matches) +
                  " matches agree on a pose, at least " + std::to_string(options.min_inliers) +
                  " needed";
    return fix;
  }
  std::vector<cv::Point3d> in_object;
  std::vector<cv::Point2d> in_image;
  std::map<size_t, int> per_anchor;
  for (int i : inliers) {
    in_object.push_back(object[static_cast<size_t>(i)]);
    in_image.push_back(image[static_cast<size_t>(i)]);
    ++per_anchor[source[static_cast<size_t>(i)].first];
  }
  cv::Mat r_cv;
  cv::Rodrigues(rvec, r_cv);
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(r_cv, r);
  cv::cv2eigen(tvec, t);
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  for (size_t i = 0; i < in_object.size(); ++i) {
    points.emplace_back(in_object[i].x, in_object[i].y, in_object[i].z);
    pixels.emplace_back(in_image[i].x, in_image[i].y);
  }
  const RefinedPose refined =
      RefinePose(points, pixels, k, {r, t}, gravity_in_phone, options.refine);
  fix.cam_from_floor = refined.cam_from_floor;
  fix.median_reprojection_px = Median(refined.errors_px);
  fix.inliers = static_cast<int>(inliers.size());
  fix.position_covariance = refined.position_covariance;
  fix.position_in_floor = refined.position_in_floor;
  fix.stages.pose_ms = lap();
  if (options.align_poi) {
    AlignToPois(b, phone_image, k, anchors, per_anchor, points, pixels, gravity_in_phone, options,
                fix);
  }
  fix.stages.align_ms = lap();
  fix.heading_deg = HeadingDeg(fix.cam_from_floor);
  const auto best =
      std::max_element(per_anchor.begin(), per_anchor.end(),
                       [](const auto& a, const auto& c) { return a.second < c.second; });
  fix.camera = anchors[best->first].camera;
  fix.poi = anchors[best->first].poi;
  fix.floor = b.pois()[*fix.poi].floor;
  fix.area = b.AreaAt(fix.floor, fix.position_in_floor.head<2>());
  const double sigma = std::sqrt(std::max(0.0, fix.position_covariance.trace()));
  if (fix.median_reprojection_px > options.max_median_reprojection_px) {
    fix.failure = "WEAK_GEOMETRY";
    fix.message = "median reprojection error " + std::to_string(fix.median_reprojection_px) +
                  " px is over the limit";
    return fix;
  }
  if (!std::isfinite(sigma) || sigma > options.max_position_sigma_m) {
    fix.failure = "WEAK_GEOMETRY";
    fix.message = "position uncertain by " + std::to_string(sigma) + " m (1 sigma)";
    return fix;
  }
  fix.appearance_ncc =
      PoiAppearanceNcc(b, anchors[best->first], phone_image, k, fix.cam_from_floor);
  fix.stages.check_ms = lap();
  if (fix.appearance_ncc < options.min_appearance_ncc) {
    fix.failure = "APPEARANCE_MISMATCH";
    fix.message = "what the phone sees does not look like " + b.pois()[*fix.poi].id + " seen by " +
                  b.cameras()[*fix.camera].id + " (NCC " + std::to_string(fix.appearance_ncc) + ")";
    return fix;
  }
  fix.ok = true;
  return fix;
}

}  // namespace camnav
