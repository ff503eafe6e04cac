// Pinhole camera intrinsics with OpenCV's distortion model, shared by fixed cameras and phones.
// Pixel coordinates follow OpenCV: x right, y down, the centre of the top-left pixel at (0, 0).
#pragma once

#include <array>
#include <optional>
#include <string>

#include <Eigen/Core>

namespace camnav {

struct Intrinsics {
  int width = 0;
  int height = 0;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  // OpenCV order [k1, k2, p1, p2, k3].
  std::array<double, 5> distortion{};

  // Empty when usable; otherwise says what is wrong ("fx must be > 0").
  std::optional<std::string> Check() const;
  Eigen::Matrix3d K() const;
  bool HasDistortion() const;
  bool Contains(const Eigen::Vector2d& pixel) const;

  // A camera with the given horizontal field of view and its principal point at the centre.
  static Intrinsics FromFieldOfView(int width, int height, double horizontal_fov_deg);
};

// Projects a point given in the camera frame (OpenCV axes: x right, y down, z forward) to
// pixels, applying distortion. Empty when the point is not in front of the camera.
std::optional<Eigen::Vector2d> ProjectToPixel(const Intrinsics& intrinsics,
                                              const Eigen::Vector3d& point_in_cam);

// The direction (z = 1) in the camera frame whose projection is `pixel`: the inverse of
// ProjectToPixel, by fixed-point iteration when there is distortion.
Eigen::Vector3d RayThroughPixel(const Intrinsics& intrinsics, const Eigen::Vector2d& pixel);

}  // namespace camnav
