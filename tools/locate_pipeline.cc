#include "tools/locate_pipeline.h"

#include <chrono>

#include <opencv2/imgproc.hpp>

#include "config/vocabulary_file.h"

namespace camnav::tools {
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::vector<CameraFrameFeatures> PrepareFrames(const Building& building,
                                               const std::map<size_t, cv::Mat>& camera_frames,
                                               const LocateOptions& options,
                                               const std::vector<LocateMethod>& methods) {
  std::vector<CameraFrameFeatures> frames;
  for (const auto& [camera, frame] : camera_frames) {
    frames.push_back(PrepareCameraFrame(building, camera, frame, options, methods));
  }
  return frames;
}

Fix LocateImage(const Building& building, const cv::Mat& phone_image, const Intrinsics& phone,
                const std::vector<CameraFrameFeatures>& frames,
                const std::optional<Eigen::Vector3d>& gravity, LocateMethod method,
                const LocateOptions& options, LocateReport* report) {
  LocateReport local;
  LocateReport& t = report ? *report : local;
  auto t0 = std::chrono::steady_clock::now();
  cv::Mat grey = phone_image;
  if (phone_image.channels() == 3) cv::cvtColor(phone_image, grey, cv::COLOR_BGR2GRAY);
  const Features phone_features = ExtractFeatures(grey, options.phone_features);
  t.phone_features_ms = MsSince(t0);
  if (t.want_camera_ranking) {
    t.camera_ranking = RankFrames(options.vocabulary.get(), phone_features, frames);
  }
  t0 = std::chrono::steady_clock::now();
  Fix fix = Locate(building, grey, phone_features, phone, frames, gravity, method, options);
  t.pose_ms = MsSince(t0);
  return fix;
}

}  // namespace camnav::tools
