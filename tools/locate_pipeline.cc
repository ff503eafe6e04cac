#include "tools/locate_pipeline.h"

namespace camnav::tools {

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
  FrameRefs refs;
  for (const CameraFrameFeatures& f : frames) refs.push_back(&f);
  PhoneFix located = LocatePhoneImage(building, phone_image, phone, refs, gravity, method, options);
  t.phone_features_ms = located.features_ms;
  t.pose_ms = located.locate_ms;
  if (t.want_camera_ranking) {
    t.camera_ranking = RankFrames(options.vocabulary.get(), located.features, frames);
  }
  Fix fix = std::move(located.fix);
  return fix;
}

}  // namespace camnav::tools
