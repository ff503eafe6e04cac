// The camera-anchored fix that uses everything the building file gives ("anchor"): each fixed
// camera's known pose and each POI's plane turn the camera's features inside the POI's view
// into 3-D points on the POI; the phone frame is matched against them and its full pose solved
// by PnP (RANSAC, then Levenberg-Marquardt). No scale ambiguity, no assumption that the phone is
// held upright, and any number of POIs and cameras at once.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/features/features.h"
#include "core/geometry/rigid3.h"

namespace camnav {

// A POI as one camera sees it in one frame: features in its view region and their 3-D points.
struct PoiAnchors {
  size_t camera = 0;
  size_t poi = 0;
  Features features;
  std::vector<Eigen::Vector3d> points_in_floor;  // one per feature
  cv::Mat frame;  // the camera frame (grey) they come from, for the appearance check
};

// The anchors of every POI that camera `camera` sees with a plane, from its current frame.
// Computed once per camera frame and shared by all sessions.
std::vector<PoiAnchors> BuildPoiAnchors(const Building& building, size_t camera,
                                        const cv::Mat& frame, const FeatureOptions& options);

struct LocateOptions {
  FeatureOptions phone_features;
  MatchOptions matching;
  int min_inliers = 15;
  double ransac_reprojection_px = 4.0;
  int ransac_iterations = 2000;
  double max_median_reprojection_px = 3.0;
  // A fix whose position's standard deviation (1 sigma, metres) is larger is refused.
  double max_position_sigma_m = 0.75;
  // Appearance check: the camera's view of the POI, warped into the phone frame through the
  // fix's pose and the POI's plane, must correlate (NCC) with what the phone sees at least this
  // well. It tells apart look-alike signs that share most features.
  double min_appearance_ncc = 0.75;

  LocateOptions() { phone_features.max_features = 3000; }
  std::optional<std::string> Check() const;
};

struct Fix {
  bool ok = false;
  std::string
      failure;  // NO_POI_MATCH, TOO_FEW_INLIERS, WEAK_GEOMETRY, APPEARANCE_MISMATCH, BAD_INPUT
  std::string message;
  std::string method;
  size_t floor = 0;
  Rigid3d cam_from_floor;
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();  // the phone camera's centre
  double heading_deg = 0.0;
  std::optional<size_t> area;
  std::optional<size_t> camera;  // the camera and POI with the most inliers
  std::optional<size_t> poi;
  int matches = 0;
  int inliers = 0;
  double median_reprojection_px = 0.0;
  double appearance_ncc = 0.0;
  Eigen::Matrix3d position_covariance = Eigen::Matrix3d::Zero();  // m^2
};

// Heading (degrees counter-clockwise from +x) of a camera's optical axis on the floor.
double HeadingDeg(const Rigid3d& cam_from_floor);

// `phone_image` (grey) is the image `phone` was extracted from.
Fix LocateAnchor(const Building& building, const cv::Mat& phone_image, const Features& phone,
                 const Intrinsics& phone_intrinsics, const std::vector<PoiAnchors>& anchors,
                 const LocateOptions& options);

// Normalised cross-correlation between the phone image and camera `anchors.camera`'s view of
// the POI warped into it by `cam_from_floor` (the phone's pose); in [-1, 1], or -1 when the POI
// is not in view.
double PoiAppearanceNcc(const Building& building, const PoiAnchors& anchors,
                        const cv::Mat& phone_image, const Intrinsics& phone_intrinsics,
                        const Rigid3d& cam_from_floor);

}  // namespace camnav
