#include "core/locate/locate.h"

#include "core/locate/anchor.h"
#include "core/locate/isat.h"

namespace camnav {

Fix Locate(const Building& b, const cv::Mat& phone_image, const Features& phone,
           const Intrinsics& k, const std::vector<CameraFrameFeatures>& frames,
           const std::optional<Eigen::Vector3d>& gravity, LocateMethod method,
           const LocateOptions& options) {
  if (const auto bad = CheckGravity(gravity)) {
    return FailedFix(LocateMethodName(method), "BAD_INPUT", *bad);
  }
  std::vector<PoiAnchors> anchors;
  // For auto, the iSAT chain only on the cameras whose POIs the anchor method cannot use.
  std::vector<CameraFrameFeatures> isat_frames;
  for (const CameraFrameFeatures& f : frames) {
    anchors.insert(anchors.end(), f.anchors.begin(), f.anchors.end());
    if (f.features.size() > 0 && UsesIsat(b, f.camera, LocateMethod::kAuto)) {
      isat_frames.push_back(f);
    }
  }
  if (method == LocateMethod::kAnchor) {
    return LocateAnchor(b, phone_image, phone, k, anchors, gravity, options);
  }
  if (method == LocateMethod::kIsat)
    return LocateIsat(b, phone_image, phone, k, frames, gravity, options);
  Fix fix;
  if (!anchors.empty()) fix = LocateAnchor(b, phone_image, phone, k, anchors, gravity, options);
  if (!fix.ok && !isat_frames.empty()) {
    Fix isat = LocateIsat(b, phone_image, phone, k, isat_frames, gravity, options);
    if (isat.ok || anchors.empty()) fix = std::move(isat);
  }
  if (fix.method.empty()) fix = FailedFix("anchor", "NO_POI_MATCH", "no camera frame shows a POI");
  fix.method = "auto:" + fix.method;
  return fix;
}

}  // namespace camnav
