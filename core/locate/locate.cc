#include "core/locate/locate.h"

#include <algorithm>

#include "core/locate/anchor.h"
#include "core/locate/isat.h"

namespace camnav {
namespace {

// The anchor method on each camera's POIs in turn: one camera's matches never dilute another's
// consensus. The camera whose fix has the most inliers is solved again with the POI alignment
// (the costly step, so only once); without a fix, the failure that got furthest.
Fix LocatePerCamera(const Building& b, const cv::Mat& phone_image, const Features& phone,
                    const Intrinsics& k, const std::vector<CameraFrameFeatures>& frames,
                    const std::optional<Eigen::Vector3d>& gravity, const LocateOptions& options) {
  static const std::vector<std::string> order = {"NO_POI_MATCH", "TOO_FEW_INLIERS", "WEAK_GEOMETRY",
                                                 "APPEARANCE_MISMATCH"};
  auto rank = [](const Fix& f) { return std::find(order.begin(), order.end(), f.failure); };
  LocateOptions quick = options;
  quick.align_poi = false;
  std::optional<Fix> failure;
  const CameraFrameFeatures* best = nullptr;
  int best_inliers = 0;
  StageTimes total;
  auto add = [&total](const StageTimes& t) {
    total.match_ms += t.match_ms;
    total.pose_ms += t.pose_ms;
    total.align_ms += t.align_ms;
    total.check_ms += t.check_ms;
  };
  for (const CameraFrameFeatures& f : frames) {
    if (f.anchors.empty()) continue;
    Fix fix = LocateAnchor(b, phone_image, phone, k, f.anchors, gravity, quick);
    add(fix.stages);
    if (fix.ok) {
      if (!best || fix.inliers > best_inliers) {
        best = &f;
        best_inliers = fix.inliers;
      }
    } else if (!failure || rank(fix) > rank(*failure) ||
               (rank(fix) == rank(*failure) && fix.matches > failure->matches)) {
      failure = std::move(fix);
    }
  }
  Fix out = failure ? *failure : FailedFix("anchor", "NO_POI_MATCH", "no camera frame shows a POI");
  if (best) {
    out = LocateAnchor(b, phone_image, phone, k, best->anchors, gravity, options);
    add(out.stages);
  }
  out.stages = total;
  return out;
}

}  // namespace

Fix Locate(const Building& b, const cv::Mat& phone_image, const Features& phone,
           const Intrinsics& k, const std::vector<CameraFrameFeatures>& frames,
           const std::optional<Eigen::Vector3d>& gravity, LocateMethod method,
           const LocateOptions& options) {
  if (const auto bad = CheckGravity(gravity)) {
    return FailedFix(LocateMethodName(method), "BAD_INPUT", *bad);
  }
  // Camera selection: the frames whose POIs look most like the phone frame, when there are many.
  std::vector<CameraFrameFeatures> selected;
  if (options.vocabulary && frames.size() > static_cast<size_t>(options.max_cameras)) {
    const std::vector<size_t> order = RankFrames(options.vocabulary.get(), phone, frames);
    for (size_t i = 0; i < static_cast<size_t>(options.max_cameras); ++i) {
      selected.push_back(frames[order[i]]);
    }
  }
  const std::vector<CameraFrameFeatures>& tried = selected.empty() ? frames : selected;
  std::vector<PoiAnchors> anchors;
  // For auto, the iSAT chain only on the cameras whose POIs the anchor method cannot use.
  std::vector<CameraFrameFeatures> isat_frames;
  for (const CameraFrameFeatures& f : tried) {
    anchors.insert(anchors.end(), f.anchors.begin(), f.anchors.end());
    if (f.features.size() > 0 && UsesIsat(b, f.camera, LocateMethod::kAuto)) {
      isat_frames.push_back(f);
    }
  }
  if (method == LocateMethod::kAnchor) {
    return LocatePerCamera(b, phone_image, phone, k, tried, gravity, options);
  }
  if (method == LocateMethod::kIsat) {
    return LocateIsat(b, phone_image, phone, k, tried, gravity, options);
  }
  Fix fix;
  if (!anchors.empty()) fix = LocatePerCamera(b, phone_image, phone, k, tried, gravity, options);
  if (!fix.ok && !isat_frames.empty()) {
    Fix isat = LocateIsat(b, phone_image, phone, k, isat_frames, gravity, options);
    if (isat.ok || anchors.empty()) fix = std::move(isat);
  }
  if (fix.method.empty()) fix = FailedFix("anchor", "NO_POI_MATCH", "no camera frame shows a POI");
  fix.method = "auto:" + fix.method;
  return fix;
}

}  // namespace camnav
