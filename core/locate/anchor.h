// The camera-anchored fix that uses everything the building file gives ("anchor"): each fixed
// camera's known pose and each POI's plane turn the camera's features inside the POI's view
// into 3-D points on the POI; the phone frame is matched against them and its full pose solved
// by PnP (RANSAC, then a Ceres refinement with the gravity reading as a prior). No scale ambiguity,
// no assumption that the phone is held upright, and any number of POIs and cameras at once.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/features/features.h"
#include "core/geometry/rigid3.h"
#include "core/locate/fix.h"

namespace camnav {

// A POI as one camera sees it in one frame: features in its view region and their 3-D points.
struct PoiAnchors {
  size_t camera = 0;
  size_t poi = 0;
  Features features;
  std::vector<Eigen::Vector3d> points_in_floor;  // one per feature
  cv::Mat frame;  // the camera frame (grey) they come from, for the appearance check
};

// The anchors of every POI that camera `camera` sees with a plane, from its current frame, and
// from views of it synthesised `tilts_deg` to either side of the POI's normal. Computed once per
// camera frame and shared by all sessions.
std::vector<PoiAnchors> BuildPoiAnchors(const Building& building, size_t camera,
                                        const cv::Mat& frame, const FeatureOptions& options,
                                        const std::vector<double>& tilts_deg = {});

// `phone_image` (grey) is the image `phone` was extracted from. The phone's gravity reading,
// when given, is a prior on its tilt in the refinement.
Fix LocateAnchor(const Building& building, const cv::Mat& phone_image, const Features& phone,
                 const Intrinsics& phone_intrinsics, const std::vector<PoiAnchors>& anchors,
                 const std::optional<Eigen::Vector3d>& gravity_in_phone,
                 const LocateOptions& options);

// Normalised cross-correlation between the phone image and camera `anchors.camera`'s view of
// the POI warped into it by `cam_from_floor` (the phone's pose); in [-1, 1], or -1 when the POI
// is not in view.
double PoiAppearanceNcc(const Building& building, const PoiAnchors& anchors,
                        const cv::Mat& phone_image, const Intrinsics& phone_intrinsics,
                        const Rigid3d& cam_from_floor);

}  // namespace camnav
