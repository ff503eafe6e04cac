// The iSAT fix (Chen et al., sections 3-4), needing only what the paper assumes is known: the
// fixed camera's intrinsics and position B, the POI's position C and its region in the camera
// frame, and a phone held upright.
//
//  1. Match the phone frame against the whole camera frame; essential matrix between the two
//     differently calibrated cameras (RANSAC, SVD with the cheirality check), R_cs and t_cs.
//  2. POI detection: inlier matches inside the POI's region; a homography camera -> phone maps
//     the POI's centre p2 to the phone frame (p1).
//  3. Triangulation of the POI (eq. 4): depths s1 and s2; the scale r = l / s2 (eq. 5) with l the
//     known camera-POI distance.
//  4. M_p (eq. 6) drops the phone's y axis; R_f (eq. 8) rotates r M_p(O_s P) onto BC, in closed
//     form; the phone's position A = B + r R_f M_p(O_s O_c) (eqs. 9-10, with the translation
//     expressed in the phone's frame, where the paper's M_p applies).
// Where the paper has a single answer and a planar POI gives two (the essential matrix of a
// plane is ambiguous), the homography's poses compete and solutions placing the phone where no
// one can stand (too high or low, outside the floor's areas, behind a wall) are dropped; two
// plausible answers far apart are refused.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/features/features.h"
#include "core/locate/camera_frame.h"
#include "core/locate/fix.h"

namespace camnav {

// `phone_image` (grey) is the image `phone` was extracted from; `frames` need `features`. With
// the phone's gravity reading, its frame is levelled before M_p instead of assumed upright.
Fix LocateIsat(const Building& building, const cv::Mat& phone_image, const Features& phone,
               const Intrinsics& phone_intrinsics, const FrameRefs& frames,
               const std::optional<Eigen::Vector3d>& gravity_in_phone,
               const LocateOptions& options);

// The rotation that makes the phone's y axis point along gravity (down) and keeps its z axis
// in the vertical plane of its optical axis: the frame where M_p's "drop y" is right.
Eigen::Matrix3d LevelFromPhone(const Eigen::Vector3d& gravity_in_phone);

// Where the phone stands (iSAT eqs. 4-10) given the relative pose cam_from_phone (unit
// translation), the POI's ray in the phone (x1) and in the camera (x2) (normalised, z = 1), the
// camera's and the POI's positions, and `level_from_phone` (identity for the paper's upright
// phone, LevelFromPhone with a gravity reading).
struct IsatSolution {
  bool ok = false;
  std::string failure, message;
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();
  double heading_rad = 0.0;
  double parallax_deg = 0.0;
  double scale = 0.0;  // r, metres per unit of the relative pose
};
IsatSolution IsatPlace(const Eigen::Matrix3d& cam_from_phone_rotation,
                       const Eigen::Vector3d& cam_from_phone_translation, const Eigen::Vector3d& x1,
                       const Eigen::Vector3d& x2, const Eigen::Vector3d& camera_in_floor,
                       const Eigen::Vector3d& poi_in_floor,
                       const Eigen::Matrix3d& level_from_phone);

// The closed-form solution of eq. 8: the angle (radians) of the 2-D rotation R_f minimising
// |bc - r R_f v|^2 for any r > 0.
double IsatFloorRotation(const Eigen::Vector2d& v, const Eigen::Vector2d& bc);

}  // namespace camnav
