// One localization of one phone image against the cameras' frames: the code path shared by
// `camnav locate` and `camnav eval` (and the daemon's sessions).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/locate/locate.h"
#include "core/place/vocabulary.h"

namespace camnav::tools {

// What LocateImage measured on the way.
struct LocateReport {
  double phone_features_ms = 0.0;
  double pose_ms = 0.0;  // matching, pose, checks
  // Set before the call to get camera_ranking: the frames' indices in camera selection's order
  // (best first). Off by default, since it costs a bag of words of the phone frame.
  bool want_camera_ranking = false;
  std::vector<size_t> camera_ranking;
};

// What the cameras' current frames offer `methods` (what the daemon caches once per frame).
std::vector<CameraFrameFeatures> PrepareFrames(const Building& building,
                                               const std::map<size_t, cv::Mat>& camera_frames,
                                               const LocateOptions& options,
                                               const std::vector<LocateMethod>& methods);

Fix LocateImage(const Building& building, const cv::Mat& phone_image, const Intrinsics& phone,
                const std::vector<CameraFrameFeatures>& frames,
                const std::optional<Eigen::Vector3d>& gravity_in_phone, LocateMethod method,
                const LocateOptions& options, LocateReport* report = nullptr);

}  // namespace camnav::tools
