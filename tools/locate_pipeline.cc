#include "tools/locate_pipeline.h"

#include <chrono>

#include <opencv2/imgproc.hpp>

namespace camnav::tools {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

bool KnownMethod(const std::string& method) { return method == "anchor" || method == "auto"; }

std::vector<PoiAnchors> AnchorsForFrames(const Building& building,
                                         const std::map<size_t, cv::Mat>& camera_frames,
                                         const LocateOptions& options) {
  std::vector<PoiAnchors> anchors;
  for (const auto& [camera, frame] : camera_frames) {
    for (auto& a : BuildPoiAnchors(building, camera, frame, options.phone_features)) {
      anchors.push_back(std::move(a));
    }
  }
  return anchors;
}

Fix LocateImage(const Building& building, const cv::Mat& phone_image, const Intrinsics& phone,
                const std::vector<PoiAnchors>& anchors, const std::string& method,
                const LocateOptions& options, LocateTimings* timings) {
  LocateTimings local;
  LocateTimings& t = timings ? *timings : local;
  auto t0 = std::chrono::steady_clock::now();
  cv::Mat grey = phone_image;
  if (phone_image.channels() == 3) cv::cvtColor(phone_image, grey, cv::COLOR_BGR2GRAY);
  const Features phone_features = ExtractFeatures(grey, options.phone_features);
  t.phone_features_ms = MsSince(t0);
  t0 = std::chrono::steady_clock::now();
  Fix fix;
  if (method == "anchor" || method == "auto") {
    fix = LocateAnchor(building, grey, phone_features, phone, anchors, options);
  } else {
    fix.failure = "BAD_INPUT";
    fix.message = "unknown method \"" + method + "\"";
  }
  if (method == "auto") fix.method = "auto:" + fix.method;
  t.pose_ms = MsSince(t0);
  return fix;
}

}  // namespace camnav::tools
