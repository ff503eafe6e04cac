#include "core/locate/camera_frame.h"

#include <algorithm>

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
  if (anchors) {
    out.anchors =
        BuildPoiAnchors(b, camera, out.grey, options.phone_features, options.poi_tilts_deg);
  }
  if (options.vocabulary) {
    for (const PoiAnchors& a : out.anchors) {
      out.poi_words.push_back(options.vocabulary->Transform(a.features.descriptors));
    }
    if (out.anchors.empty() && out.features.size() > 0) {
      for (const Poi& poi : b.pois()) {
        for (const PoiView& view : poi.views) {
          if (view.camera != camera) continue;
          std::vector<cv::Point2f> region;
          for (const auto& q : view.region_px) {
            region.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
          }
          out.poi_words.push_back(
              options.vocabulary->Transform(SelectInPolygon(out.features, region).descriptors));
        }
      }
    }
  }
  return out;
}

std::vector<size_t> RankFrames(const Vocabulary* vocabulary, const Features& phone,
                               const std::vector<CameraFrameFeatures>& frames) {
  FrameRefs refs;
  for (const CameraFrameFeatures& f : frames) refs.push_back(&f);
  return RankFrames(vocabulary, phone, refs);
}

std::vector<size_t> RankFrames(const Vocabulary* vocabulary, const Features& phone,
                               const FrameRefs& frames) {
  std::vector<size_t> order(frames.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  if (!vocabulary) return order;
  // The POI views of every frame in one inverted index; a frame scores as its best view. (Built
  // per call: the frames tried change from call to call.)
  BowIndex index;
  std::vector<size_t> frame_of_view;
  for (size_t i = 0; i < frames.size(); ++i) {
    for (const BowVector& w : frames[i]->poi_words) {
      index.Add(w);
      frame_of_view.push_back(i);
    }
  }
  const std::vector<double> view_score = index.Scores(vocabulary->Transform(phone.descriptors));
  std::vector<double> score(frames.size(), 0.0);
  for (size_t v = 0; v < view_score.size(); ++v) {
    score[frame_of_view[v]] = std::max(score[frame_of_view[v]], view_score[v]);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t c) { return score[a] > score[c]; });
  return order;
}

}  // namespace camnav
