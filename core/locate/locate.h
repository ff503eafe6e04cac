// One phone frame against the cameras' current frames, by a chosen method: the entry point the
// `camnav locate`/`eval` commands and the daemon's sessions share.
//   anchor  PnP against the POIs' 3-D anchors (needs camera orientations and POI planes)
//   isat    the paper's chain (needs only camera and POI positions and POI regions)
//   auto    anchor where the building allows it, isat for the cameras and POIs it cannot use
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/locate/camera_frame.h"
#include "core/locate/fix.h"

namespace camnav {

// `phone_image` is grey; `phone` its features (options.phone_features); `gravity_in_phone` the
// phone's accelerometer reading with the frame (m/s^2, the phone camera's axes), when it has one.
Fix Locate(const Building& building, const cv::Mat& phone_image, const Features& phone,
           const Intrinsics& phone_intrinsics, const std::vector<CameraFrameFeatures>& frames,
           const std::optional<Eigen::Vector3d>& gravity_in_phone, LocateMethod method,
           const LocateOptions& options);
// The same over frames held elsewhere (the daemon's per-camera caches), without copying them.
Fix Locate(const Building& building, const cv::Mat& phone_image, const Features& phone,
           const Intrinsics& phone_intrinsics, const FrameRefs& frames,
           const std::optional<Eigen::Vector3d>& gravity_in_phone, LocateMethod method,
           const LocateOptions& options);

// What one phone image gives: its features (grey when the image is BGR) and its fix, with the
// time each took. The per-frame work of sessions, `POST /api/v1/locate` and `camnav locate`.
struct PhoneFix {
  Fix fix;
  Features features;
  double features_ms = 0.0;
  double locate_ms = 0.0;  // matching, pose, checks
};
PhoneFix LocatePhoneImage(const Building& building, const cv::Mat& phone_image,
                          const Intrinsics& phone_intrinsics, const FrameRefs& frames,
                          const std::optional<Eigen::Vector3d>& gravity_in_phone,
                          LocateMethod method, const LocateOptions& options);

}  // namespace camnav
