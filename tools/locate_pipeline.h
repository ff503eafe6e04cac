// One localization of one phone image against the cameras' frames: the code path shared by
// `camnav locate` and `camnav eval` (and the daemon's sessions).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/locate/locate.h"

namespace camnav::tools {

struct LocateTimings {
  double phone_features_ms = 0.0;
  double pose_ms = 0.0;  // matching, pose, checks
};

// What the cameras' current frames offer `methods` (what the daemon caches once per frame).
std::vector<CameraFrameFeatures> PrepareFrames(const Building& building,
                                               const std::map<size_t, cv::Mat>& camera_frames,
                                               const LocateOptions& options,
                                               const std::vector<LocateMethod>& methods);

Fix LocateImage(const Building& building, const cv::Mat& phone_image, const Intrinsics& phone,
                const std::vector<CameraFrameFeatures>& frames,
                const std::optional<Eigen::Vector3d>& gravity_in_phone, LocateMethod method,
                const LocateOptions& options, LocateTimings* timings = nullptr);

}  // namespace camnav::tools
