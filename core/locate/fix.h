// What every localization method returns (a Fix) and the options they share.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/building/building.h"
#include "core/features/features.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/two_view.h"
#include "core/locate/pose_refine.h"

namespace camnav {

class Vocabulary;

// The iSAT chain (essential matrix, triangulation, scale, 3-D to 2-D projection).
struct IsatOptions {
  RelativePoseOptions pose;
  // Inlier matches inside the POI's region in the camera frame: fewer means no POI detected.
  int min_poi_matches = 10;
  double homography_px = 4.0;  // RANSAC threshold of the POI's homography camera -> phone
  // Angle at the POI between the rays from the two cameras: below it the triangle
  // O_c O_s P (iSAT Fig. 4b) is too flat for its depths to mean anything.
  double min_parallax_deg = 2.0;
  // When this share of the relative pose's inliers lies on the POI's plane, the plane's own
  // poses (the homography's decompositions) compete with the essential matrix's.
  double planar_share = 0.6;
  // Where a phone can be (metres above the floor): a solution elsewhere is rejected.
  double min_phone_height_m = 0.3;
  double max_phone_height_m = 2.5;
  // Two plausible solutions this far apart, the second with at least this share of the first's
  // inliers, make the fix ambiguous: refused.
  double ambiguity_m = 1.0;
  double ambiguity_ratio = 0.9;

  IsatOptions() {
    pose.ransac_threshold_px = 2.0;
    pose.min_inliers = 15;
  }
  std::optional<std::string> Check() const;
};

struct LocateOptions {
  FeatureOptions phone_features;
  // Over the whole camera frame (iSAT's relative pose); of phone_features' type whatever `type`
  // says here.
  FeatureOptions camera_features;
  MatchOptions matching;
  IsatOptions isat;
  PoseRefineOptions refine;
  // Camera selection: with a vocabulary and more camera frames than max_cameras, only the
  // max_cameras whose POIs' bags of words score best against the phone frame are tried.
  std::shared_ptr<const Vocabulary> vocabulary;
  int max_cameras = 4;
  // Steep views of each POI synthesised from the camera's (degrees from its normal) and added
  // to its anchors, so that phones far to the side still match. Off by default: {-60, 60} fixes
  // more steep and far frames, more precisely, but adds about 13 ms of matching at 720p
  // (README, Localization).
  std::vector<double> poi_tilts_deg;
  // After the feature-based pose, align each matched POI's whole region with the phone frame
  // (sub-pixel, every pixel) and solve again on it; the alignment may move the POI's corners
  // by at most align_max_shift_px.
  bool align_poi = true;
  double align_max_shift_px = 6.0;
  int align_iterations = 20;
  int min_inliers = 15;
  double ransac_reprojection_px = 4.0;
  int ransac_iterations = 2000;
  double max_median_reprojection_px = 3.0;
  // A fix whose position's standard deviation (1 sigma, metres) is larger is refused.
  double max_position_sigma_m = 0.75;
  // Appearance check: the camera's view of the POI, warped into the phone frame through the
  // fix's pose and the POI's plane, must correlate (NCC) with what the phone sees at least this
  // well. It tells apart look-alike signs that share most features: over the suites true fixes
  // score >= 0.90, look-alikes <= 0.75.
  double min_appearance_ncc = 0.80;

  LocateOptions() {
    phone_features.max_features = 3000;
    camera_features.max_features = 4000;
  }
  std::optional<std::string> Check() const;
};

// Where a fix's time went (milliseconds, wall clock).
struct StageTimes {
  double match_ms = 0.0;  // matching against the cameras' features
  double pose_ms = 0.0;   // RANSAC and refinement (the whole iSAT chain for isat)
  double align_ms = 0.0;  // POI region alignment and the pose on it
  double check_ms = 0.0;  // appearance check

  StageTimes& operator+=(const StageTimes& other);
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
  StageTimes stages;
};

// Milliseconds since the last call (or construction): for StageTimes.
class Lap {
 public:
  Lap();
  double operator()();

 private:
  int64_t last_ns_;
};

// Heading (degrees counter-clockwise from +x) of a camera's optical axis on the floor.
double HeadingDeg(const Rigid3d& cam_from_floor);

// Empty when a phone's gravity reading (m/s^2, the phone camera's axes) is usable: finite and
// of plausible length (0.5 g to 1.5 g); otherwise what is wrong.
std::optional<std::string> CheckGravity(const std::optional<Eigen::Vector3d>& gravity_in_phone);
// A phone's attitude reading, a unit quaternion [w, x, y, z] (ref_from_cam): an error when it is
// not four finite numbers of length about 1.
std::optional<std::string> CheckAttitude(const std::optional<Eigen::Vector4d>& attitude_wxyz);

// Of two failed fixes, whether `candidate` explains better why there is no fix than `current`:
// it got further along the chain (NO_POI_MATCH, TOO_FEW_INLIERS, WEAK_GEOMETRY,
// APPEARANCE_MISMATCH), or as far with more matches.
bool ExplainsBetter(const Fix& candidate, const Fix& current);

// Empty when a fix is physically possible in `building`: on its floor (inside the bounds of its
// walls and areas), with no wall between the phone and the POI it saw. Otherwise why not: the
// mirror image of the true pose through a small, distant POI's plane fits the features almost
// as well and often lands behind a wall or outside the building.
std::optional<std::string> Implausible(const Building& building, const Fix& fix);

// A failed fix of `method` with its reason.
Fix FailedFix(const std::string& method, const std::string& failure, const std::string& message);

}  // namespace camnav
