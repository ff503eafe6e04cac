// What one fixed camera's current frame offers every session: its features over the whole frame
// (the iSAT relative pose) and the 3-D anchors of the POIs it sees (the anchor method). Built
// once per camera frame and shared read-only.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/features/features.h"
#include "core/locate/anchor.h"
#include "core/locate/fix.h"
#include "core/place/vocabulary.h"

namespace camnav {

enum class LocateMethod { kAnchor, kIsat, kAuto };

std::optional<LocateMethod> ParseLocateMethod(const std::string& name);  // anchor, isat, auto
const char* LocateMethodName(LocateMethod method);

struct CameraFrameFeatures {
  size_t camera = 0;
  cv::Mat grey;
  Features features;                 // the whole frame; empty when no method run needs it
  std::vector<PoiAnchors> anchors;   // POIs with a plane, when the camera's pose is known
  std::vector<BowVector> poi_words;  // each POI view's bag of words, with a vocabulary
};

// Frames by reference, for the methods that try a subset of them.
using FrameRefs = std::vector<const CameraFrameFeatures*>;

// The frames in the order camera selection tries them: by the best score of any of their POIs'
// bags of words against the phone's; the frames' own order without a vocabulary.
std::vector<size_t> RankFrames(const Vocabulary* vocabulary, const Features& phone,
                               const std::vector<CameraFrameFeatures>& frames);
std::vector<size_t> RankFrames(const Vocabulary* vocabulary, const Features& phone,
                               const FrameRefs& frames);

// True when `method` would use the iSAT chain for camera `camera`: asked for, or `auto` and the
// camera sees a POI the anchor method cannot use (no plane, or the camera's orientation unknown).
bool UsesIsat(const Building& building, size_t camera, LocateMethod method);

// Computes only what `methods` need (features over the whole frame for the iSAT chain, POI
// anchors for the anchor method).
CameraFrameFeatures PrepareCameraFrame(const Building& building, size_t camera,
                                       const cv::Mat& frame, const LocateOptions& options,
                                       const std::vector<LocateMethod>& methods);

}  // namespace camnav
