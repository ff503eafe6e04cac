// One localization of one phone image against the cameras' frames: the code path shared by
// `camnav locate` and `camnav eval` (and, later, the daemon's sessions).
#pragma once

#include <map>
#include <memory>
#include <string>

#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/locate/anchor.h"

namespace camnav::tools {

struct LocateTimings {
  double phone_features_ms = 0.0;
  double pose_ms = 0.0;  // matching, PnP, checks
};

// Methods this build can run, in the order `auto` prefers them.
bool KnownMethod(const std::string& method);

// The POI anchors of the cameras' current frames (what the daemon caches once per frame).
std::vector<PoiAnchors> AnchorsForFrames(const Building& building,
                                         const std::map<size_t, cv::Mat>& camera_frames,
                                         const LocateOptions& options);

Fix LocateImage(const Building& building, const cv::Mat& phone_image, const Intrinsics& phone,
                const std::vector<PoiAnchors>& anchors, const std::string& method,
                const LocateOptions& options, LocateTimings* timings = nullptr);

}  // namespace camnav::tools
