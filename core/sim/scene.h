// Synthetic scenes for measuring camnav: textured planar surfaces (walls, floor, ceiling, POIs,
// posters, people cut-outs) and lights, in the floor frame of one floor. Rendered exactly by
// ray casting (render.h).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

namespace camnav::sim {

// An image with its mip chain, linear-light float BGR in [0, 1], and an optional alpha mask.
class Texture {
 public:
  // `bgr` is 8-bit BGR (3 channels) or grey; `alpha` (optional) 8-bit, same size; 0 = transparent.
  Texture(const cv::Mat& bgr, const cv::Mat& alpha = cv::Mat());

  int width() const { return levels_[0].cols; }
  int height() const { return levels_[0].rows; }
  bool has_alpha() const { return !alpha_.empty(); }

  // Trilinear sample at texture coordinates (s, t) in texels of level 0 (x right, y down),
  // `footprint` texels of level 0 per sample. `wrap` repeats the texture, otherwise clamps.
  Eigen::Vector3f Sample(double s, double t, double footprint, bool wrap) const;
  // Alpha in [0, 1] at level 0, nearest texel; 1 without an alpha mask.
  float Alpha(double s, double t) const;

 private:
  Eigen::Vector3f SampleLevel(size_t level, double s, double t, bool wrap) const;
  std::vector<cv::Mat> levels_;  // CV_32FC3
  cv::Mat alpha_;                // CV_8UC1, level 0 size; empty: opaque
};

// A parallelogram: points origin + a * u_edge + b * v_edge for a, b in [0, 1]. The texture's
// x axis runs along u_edge and its y axis along v_edge (so for a wall, v_edge points down); it
// reads the right way round from the side Front() points to. Both sides are visible.
struct Surface {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d u_edge = Eigen::Vector3d::UnitX();
  Eigen::Vector3d v_edge = Eigen::Vector3d::UnitY();
  std::shared_ptr<const Texture> texture;
  // Metres one texture repeat spans along u and v; <= 0 stretches the texture over the surface.
  double tile_u_m = 0.0;
  double tile_v_m = 0.0;
  // Uniform colour multiplier (albedo tint).
  Eigen::Vector3f tint = Eigen::Vector3f::Ones();
  bool lit = true;  // shaded by the scene's lights (false: emits its texture as is)
  // Ground-truth label written into the label image: 0 for the building, > 0 for people.
  int label = 0;
  std::string name;

  Eigen::Vector3d Front() const { return v_edge.cross(u_edge).normalized(); }
  Eigen::Vector3d Center() const { return origin + 0.5 * (u_edge + v_edge); }
};

struct PointLight {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double intensity = 1.0;
  double range_m = 6.0;  // falloff 1 / (1 + (d / range)^2), windowed to zero at 3 ranges
};

struct Lighting {
  double ambient = 0.35;
  std::vector<PointLight> lights;
  Eigen::Vector3f tint = Eigen::Vector3f::Ones();  // colour of the light (BGR)
};

struct Scene {
  std::vector<Surface> surfaces;
  Lighting lighting;
  Eigen::Vector3f background = Eigen::Vector3f::Zero();  // where no surface is hit
};

// The rectangle of a wall-mounted item (sign, poster) centred on `center`, facing along
// `normal` (out of the wall), `up` being the item's up direction; texture upright as seen from
// in front.
Surface FacingRectangle(const Eigen::Vector3d& center, const Eigen::Vector3d& normal,
                        const Eigen::Vector3d& up, double width_m, double height_m);

}  // namespace camnav::sim
