#include "core/geometry/camera.h"

#include <cmath>

namespace camnav {

std::optional<std::string> Intrinsics::Check() const {
  if (width <= 0) return "width must be > 0";
  if (height <= 0) return "height must be > 0";
  if (!(fx > 0.0) || !std::isfinite(fx)) return "fx must be > 0";
  if (!(fy > 0.0) || !std::isfinite(fy)) return "fy must be > 0";
  if (!std::isfinite(cx) || cx < 0.0 || cx > width) return "cx must lie in [0, width]";
  if (!std::isfinite(cy) || cy < 0.0 || cy > height) return "cy must lie in [0, height]";
  for (double d : distortion) {
    if (!std::isfinite(d)) return "distortion coefficients must be finite";
  }
  return std::nullopt;
}

Eigen::Matrix3d Intrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

bool Intrinsics::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

bool Intrinsics::Contains(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= 0.0 && pixel.y() >= 0.0 && pixel.x() <= width && pixel.y() <= height;
}

Intrinsics Intrinsics::FromFieldOfView(int width, int height, double horizontal_fov_deg) {
  Intrinsics k;
  k.width = width;
  k.height = height;
  const double half_fov = horizontal_fov_deg * M_PI / 360.0;
  k.fx = k.fy = 0.5 * width / std::tan(half_fov);
  k.cx = 0.5 * width;
  k.cy = 0.5 * height;
  return k;
}

std::optional<Eigen::Vector2d> ProjectToPixel(const Intrinsics& intrinsics,
                                              const Eigen::Vector3d& point_in_cam) {
  if (!(point_in_cam.z() > 1e-9)) return std::nullopt;
  const double x = point_in_cam.x() / point_in_cam.z();
  const double y = point_in_cam.y() / point_in_cam.z();
  const auto& d = intrinsics.distortion;
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  const double xd = x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
  return Eigen::Vector2d(intrinsics.fx * xd + intrinsics.cx, intrinsics.fy * yd + intrinsics.cy);
}

Eigen::Vector3d RayThroughPixel(const Intrinsics& intrinsics, const Eigen::Vector2d& pixel) {
  const double xd = (pixel.x() - intrinsics.cx) / intrinsics.fx;
  const double yd = (pixel.y() - intrinsics.cy) / intrinsics.fy;
  if (!intrinsics.HasDistortion()) return {xd, yd, 1.0};
  const auto& d = intrinsics.distortion;
  double x = xd;
  double y = yd;
  for (int i = 0; i < 20; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double dx = 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
    const double dy = d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {x, y, 1.0};
}

}  // namespace camnav
