#include "core/locate/locate.h"

#include <opencv2/imgproc.hpp>

#include "core/locate/anchor.h"
#include "core/locate/isat.h"

namespace camnav {
namespace {

void RefuseImplausible(const Building& b, Fix& fix) {
  if (!fix.ok) return;
  if (const auto why = Implausible(b, fix)) {
    fix.ok = false;
    fix.failure = "WEAK_GEOMETRY";
    fix.message = *why;
  }
}

// The anchor method on each camera's POIs in turn: one camera's matches never dilute another's
// consensus. The camera whose fix has the most inliers is solved again with the POI alignment
// (the costly step, so only once); without a fix, the failure that got furthest.
Fix LocatePerCamera(const Building& b, const cv::Mat& phone_image, const Features& phone,
                    const Intrinsics& k, const FrameRefs& frames,
                    const std::optional<Eigen::Vector3d>& gravity, const LocateOptions& options) {
  LocateOptions quick = options;
  quick.align_poi = false;
  std::optional<Fix> failure;
  const CameraFrameFeatures* best = nullptr;
  int best_inliers = 0;
  StageTimes total;
  for (const CameraFrameFeatures* f : frames) {
    if (f->anchors.empty()) continue;
    Fix fix = LocateAnchor(b, phone_image, phone, k, f->anchors, gravity, quick);
    total += fix.stages;
    RefuseImplausible(b, fix);
    if (fix.ok) {
      if (!best || fix.inliers > best_inliers) {
        best = f;
        best_inliers = fix.inliers;
      }
    } else if (!failure || ExplainsBetter(fix, *failure)) {
      failure = std::move(fix);
    }
  }
  Fix out = failure ? *failure : FailedFix("anchor", "NO_POI_MATCH", "no camera frame shows a POI");
  if (best) {
    out = LocateAnchor(b, phone_image, phone, k, best->anchors, gravity, options);
    total += out.stages;
    RefuseImplausible(b, out);
  }
  out.stages = total;
  return out;
}

}  // namespace

Fix Locate(const Building& b, const cv::Mat& phone_image, const Features& phone,
           const Intrinsics& k, const std::vector<CameraFrameFeatures>& frames,
           const std::optional<Eigen::Vector3d>& gravity, LocateMethod method,
           const LocateOptions& options) {
  FrameRefs refs;
  for (const CameraFrameFeatures& f : frames) refs.push_back(&f);
  return Locate(b, phone_image, phone, k, refs, gravity, method, options);
}

Fix Locate(const Building& b, const cv::Mat& phone_image, const Features& phone,
           const Intrinsics& k, const FrameRefs& frames,
           const std::optional<Eigen::Vector3d>& gravity, LocateMethod method,
           const LocateOptions& options) {
  if (const auto bad = CheckGravity(gravity)) {
    return FailedFix(LocateMethodName(method), "BAD_INPUT", *bad);
  }
  // Camera selection: the frames whose POIs look most like the phone frame, when there are many.
  FrameRefs tried;
  if (options.vocabulary && frames.size() > static_cast<size_t>(options.max_cameras)) {
    const std::vector<size_t> order = RankFrames(options.vocabulary.get(), phone, frames);
    for (size_t i = 0; i < static_cast<size_t>(options.max_cameras); ++i) {
      tried.push_back(frames[order[i]]);
    }
  } else {
    tried = frames;
  }
  if (method == LocateMethod::kAnchor) {
    return LocatePerCamera(b, phone_image, phone, k, tried, gravity, options);
  }
  if (method == LocateMethod::kIsat) {
    Fix fix = LocateIsat(b, phone_image, phone, k, tried, gravity, options);
    RefuseImplausible(b, fix);
    return fix;
  }
  // auto: the iSAT chain only on the cameras whose POIs the anchor method cannot use.
  bool has_anchors = false;
  FrameRefs isat_frames;
  for (const CameraFrameFeatures* f : tried) {
    has_anchors = has_anchors || !f->anchors.empty();
    if (f->features.size() > 0 && UsesIsat(b, f->camera, LocateMethod::kAuto)) {
      isat_frames.push_back(f);
    }
  }
  Fix fix;
  if (has_anchors) fix = LocatePerCamera(b, phone_image, phone, k, tried, gravity, options);
  if (!fix.ok && !isat_frames.empty()) {
    Fix isat = LocateIsat(b, phone_image, phone, k, isat_frames, gravity, options);
    RefuseImplausible(b, isat);
    if (isat.ok || !has_anchors) fix = std::move(isat);
  }
  if (fix.method.empty()) fix = FailedFix("anchor", "NO_POI_MATCH", "no camera frame shows a POI");
  fix.method = "auto:" + fix.method;
  return fix;
}

PhoneFix LocatePhoneImage(const Building& b, const cv::Mat& phone_image, const Intrinsics& k,
                          const FrameRefs& frames, const std::optional<Eigen::Vector3d>& gravity,
                          LocateMethod method, const LocateOptions& options) {
  PhoneFix out;
  Lap lap;
  cv::Mat grey = phone_image;
  if (grey.channels() == 3) cv::cvtColor(phone_image, grey, cv::COLOR_BGR2GRAY);
  out.features = ExtractFeatures(grey, options.phone_features);
  out.features_ms = lap();
  out.fix = Locate(b, grey, out.features, k, frames, gravity, method, options);
  out.locate_ms = lap();
  return out;
}

}  // namespace camnav
