#include "core/locate/camera_frame.h"

#include <opencv2/imgproc.hpp>

namespace camnav {

std::optional<LocateMethod> ParseLocateMethod(const std::string& name) {
  if (name == "anchor") return LocateMethod::kAnchor;
  if (name == "isat") return LocateMethod::kIsat;
  if (name == "auto") return LocateMethod::kAuto;
  return std::nullopt;
}

const char* LocateMethodName(LocateMethod method) {
  switch (method) {
    case LocateMethod::kAnchor:
      return "anchor";
    case LocateMethod::kIsat:
      return "isat";
    case LocateMethod::kAuto:
      return "auto";
  }
  return "?";
}

bool UsesIsat(const Building& b, size_t camera, LocateMethod method) {
  if (method == LocateMethod::kIsat) return true;
  if (method != LocateMethod::kAuto) return false;
  for (const Poi& poi : b.pois()) {
    for (const PoiView& view : poi.views) {
      if (view.camera != camera) continue;
      if (!poi.plane || !b.cameras()[camera].cam_from_floor) return true;
    }
  }
  return false;
}

CameraFrameFeatures PrepareCameraFrame(const Building& b, size_t camera, const cv::Mat& frame,
                                       const LocateOptions& options,
                                       const std::vector<LocateMethod>& methods) {
  CameraFrameFeatures out;
  out.camera = camera;
  if (frame.empty()) return out;
  out.grey = frame;
  if (frame.channels() == 3) cv::cvtColor(frame, out.grey, cv::COLOR_BGR2GRAY);
  bool whole_frame = false, anchors = false;
  for (LocateMethod m : methods) {
    whole_frame = whole_frame || UsesIsat(b, camera, m);
    anchors = anchors || m != LocateMethod::kIsat;
  }
  if (whole_frame) {
    // The camera's features must be of the phone's kind to match.
    FeatureOptions whole = options.camera_features;
    whole.type = options.phone_features.type;
    out.features = ExtractFeatures(out.grey, whole);
  }
  if (anchors) out.anchors = BuildPoiAnchors(b, camera, out.grey, options.phone_features);
  return out;
}

}  // namespace camnav
