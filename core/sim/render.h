// Exact rendering of a Scene by ray casting: every sample's ray is intersected with every
// surface, the nearest opaque hit is shaded and its texture sampled with mip-mapping.
#pragma once

#include <optional>
#include <string>

#include <opencv2/core/mat.hpp>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/sim/scene.h"

namespace camnav::sim {

struct RenderOptions {
  int samples_per_axis = 2;  // supersampling: n x n rays per pixel
  double near_m = 0.02;      // hits closer than this are ignored

  std::optional<std::string> Check() const;
};

struct Rendering {
  cv::Mat linear;       // CV_32FC3, linear light, before the camera's response (nuisance.h)
  cv::Mat depth;        // CV_32FC1, camera z of the pixel centre's hit; 0 where nothing is hit
  cv::Mat labels;       // CV_16UC1, Surface::label at the pixel centre (people > 0)
  cv::Mat surface_ids;  // CV_16UC1, 1 + index into Scene::surfaces at the pixel centre; 0: none
};

Rendering Render(const Scene& scene, const Intrinsics& intrinsics, const Rigid3d& cam_from_floor,
                 const RenderOptions& options = {});

}  // namespace camnav::sim
