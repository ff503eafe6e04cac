#include "core/sim/render.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace camnav::sim {
namespace {

// Per-render constants of one surface.
struct Prepared {
  const Surface* surface;
  uint16_t id;             // 1 + index in the scene
  Eigen::Vector3d n;       // u x v (not normalised)
  Eigen::Vector3d a_axis;  // a = (P - o) . a_axis
  Eigen::Vector3d b_axis;  // b = (P - o) . b_axis
  Eigen::Vector3d unit_n;
  double n_dot_o_minus_c;  // n . (origin - camera centre)
  double texels_u;         // texels across the whole u edge
  double texels_v;
  double texels_per_m;
  bool wrap;
  // Pixels the surface may cover (inclusive); the whole image when it reaches behind the camera.
  int x0, x1, y0, y1;
};

struct Hit {
  const Prepared* p = nullptr;
  double lambda = std::numeric_limits<double>::infinity();
  double a = 0.0;
  double b = 0.0;
};

// Irradiance at `point` on the surface side facing the viewer: ambient plus point lights with
// a windowed inverse-square falloff (zero beyond 3 ranges, so far lights cost little).
double Irradiance(const Scene& scene, const Prepared& p, const Eigen::Vector3d& point,
                  const Eigen::Vector3d& ray) {
  const Eigen::Vector3d n = p.unit_n.dot(ray) > 0 ? Eigen::Vector3d(-p.unit_n) : p.unit_n;
  double light = scene.lighting.ambient;
  for (const PointLight& l : scene.lighting.lights) {
    const Eigen::Vector3d to_light = l.position - point;
    const double d2 = to_light.squaredNorm();
    const double cutoff2 = 9.0 * l.range_m * l.range_m;
    if (d2 >= cutoff2 || d2 < 1e-12) continue;
    const double along = n.dot(to_light);
    if (along <= 0) continue;
    const double window = (1.0 - d2 / cutoff2) * (1.0 - d2 / cutoff2);
    const double falloff = window / (1.0 + d2 / (l.range_m * l.range_m));
    light += l.intensity * along / std::sqrt(d2) * falloff;
  }
  return light;
}

}  // namespace

std::optional<std::string> RenderOptions::Check() const {
  if (samples_per_axis < 1 || samples_per_axis > 8) return "samples_per_axis must be in [1, 8]";
  if (!(near_m > 0)) return "near_m must be > 0";
  return std::nullopt;
}

Rendering Render(const Scene& scene, const Intrinsics& k, const Rigid3d& cam_from_floor,
                 const RenderOptions& options) {
  const Eigen::Matrix3d floor_from_cam_r = cam_from_floor.rotation.transpose();
  const Eigen::Vector3d center = -(floor_from_cam_r * cam_from_floor.translation);

  std::vector<Prepared> prepared;
  prepared.reserve(scene.surfaces.size());
  for (size_t i = 0; i < scene.surfaces.size(); ++i) {
    const Surface& s = scene.surfaces[i];
    if (!s.texture) continue;
    Prepared p;
    p.surface = &s;
    p.id = static_cast<uint16_t>(std::min<size_t>(i + 1, 65535));
    p.n = s.u_edge.cross(s.v_edge);
    const double n2 = p.n.squaredNorm();
    if (n2 <= 1e-18) continue;
    p.unit_n = p.n / std::sqrt(n2);
    p.a_axis = s.v_edge.cross(p.n) / n2;
    p.b_axis = p.n.cross(s.u_edge) / n2;
    p.n_dot_o_minus_c = p.n.dot(s.origin - center);
    const double len_u = s.u_edge.norm();
    const double len_v = s.v_edge.norm();
    p.wrap = s.tile_u_m > 0 && s.tile_v_m > 0;
    const double reps_u = p.wrap ? len_u / s.tile_u_m : 1.0;
    const double reps_v = p.wrap ? len_v / s.tile_v_m : 1.0;
    p.texels_u = reps_u * s.texture->width();
    p.texels_v = reps_v * s.texture->height();
    p.texels_per_m = std::max(p.texels_u / len_u, p.texels_v / len_v);
    // Screen-space bounds from points along the edges (edges curve under distortion).
    p.x0 = 0;
    p.x1 = k.width - 1;
    p.y0 = 0;
    p.y1 = k.height - 1;
    bool behind = false;
    double lo_x = 1e18, hi_x = -1e18, lo_y = 1e18, hi_y = -1e18;
    constexpr int kSteps = 8;
    const Eigen::Vector3d corners[4] = {s.origin, s.origin + s.u_edge,
                                        s.origin + s.u_edge + s.v_edge, s.origin + s.v_edge};
    for (int c = 0; c < 4 && !behind; ++c) {
      for (int step = 0; step < kSteps; ++step) {
        const Eigen::Vector3d q =
            corners[c] + (corners[(c + 1) % 4] - corners[c]) * (static_cast<double>(step) / kSteps);
        const Eigen::Vector3d in_cam = cam_from_floor * q;
        if (in_cam.z() < options.near_m) {
          behind = true;
          break;
        }
        const auto px = ProjectToPixel(k, in_cam);
        lo_x = std::min(lo_x, px->x());
        hi_x = std::max(hi_x, px->x());
        lo_y = std::min(lo_y, px->y());
        hi_y = std::max(hi_y, px->y());
      }
    }
    if (!behind) {
      const double pad = 2.0 + (k.HasDistortion() ? 0.01 * k.width : 0.0);
      p.x0 = static_cast<int>(std::max(0.0, std::floor(lo_x - pad)));
      p.x1 = static_cast<int>(std::min(k.width - 1.0, std::ceil(hi_x + pad)));
      p.y0 = static_cast<int>(std::max(0.0, std::floor(lo_y - pad)));
      p.y1 = static_cast<int>(std::min(k.height - 1.0, std::ceil(hi_y + pad)));
      if (p.x0 > p.x1 || p.y0 > p.y1) continue;  // off screen
    }
    prepared.push_back(p);
  }

  const int n = options.samples_per_axis;
  const double focal = 0.5 * (k.fx + k.fy);
  Rendering out;
  out.linear.create(k.height, k.width, CV_32FC3);
  out.depth.create(k.height, k.width, CV_32FC1);
  out.labels.create(k.height, k.width, CV_16UC1);
  out.surface_ids.create(k.height, k.width, CV_16UC1);

  std::vector<const Prepared*> row_candidates;
  std::vector<const Prepared*> candidates;
  auto cast = [&](const Eigen::Vector3d& ray) {
    Hit best;
    for (const Prepared* pp : candidates) {
      const Prepared& p = *pp;
      const double nd = p.n.dot(ray);
      if (std::abs(nd) < 1e-12) continue;
      const double lambda = p.n_dot_o_minus_c / nd;
      if (!(lambda > 0) || lambda >= best.lambda) continue;
      const Eigen::Vector3d rel = center + lambda * ray - p.surface->origin;
      const double a = rel.dot(p.a_axis);
      if (a < 0.0 || a > 1.0) continue;
      const double b = rel.dot(p.b_axis);
      if (b < 0.0 || b > 1.0) continue;
      if (p.surface->texture->has_alpha() &&
          p.surface->texture->Alpha(a * p.surface->texture->width(),
                                    b * p.surface->texture->height()) < 0.5f) {
        continue;
      }
      best = {&p, lambda, a, b};
    }
    return best;
  };

  for (int y = 0; y < k.height; ++y) {
    auto* row = out.linear.ptr<cv::Vec3f>(y);
    auto* depth_row = out.depth.ptr<float>(y);
    auto* label_row = out.labels.ptr<uint16_t>(y);
    auto* id_row = out.surface_ids.ptr<uint16_t>(y);
    row_candidates.clear();
    for (const Prepared& p : prepared) {
      if (y >= p.y0 && y <= p.y1) row_candidates.push_back(&p);
    }
    for (int x = 0; x < k.width; ++x) {
      candidates.clear();
      for (const Prepared* p : row_candidates) {
        if (x >= p->x0 && x <= p->x1) candidates.push_back(p);
      }
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      const Prepared* shaded_surface = nullptr;
      float shaded_light = 0.0f;
      for (int sy = 0; sy < n; ++sy) {
        for (int sx = 0; sx < n; ++sx) {
          const Eigen::Vector2d pixel(x + (sx + 0.5) / n - 0.5, y + (sy + 0.5) / n - 0.5);
          const Eigen::Vector3d ray_cam = RayThroughPixel(k, pixel);
          const Eigen::Vector3d ray = floor_from_cam_r * ray_cam;
          const Hit hit = cast(ray);
          if (hit.p == nullptr || hit.lambda * ray_cam.z() < options.near_m) {
            sum += scene.background;
            continue;
          }
          const Eigen::Vector3d point = center + hit.lambda * ray;
          // Metres one sample spans at the hit, widened by the viewing angle.
          const double cos_view = std::max(0.05, std::abs(hit.p->unit_n.dot(ray.normalized())));
          const double metres = hit.lambda * ray.norm() / (focal * n) / std::sqrt(cos_view);
          const Eigen::Vector3f albedo =
              hit.p->surface->texture->Sample(hit.a * hit.p->texels_u, hit.b * hit.p->texels_v,
                                              metres * hit.p->texels_per_m, hit.p->wrap);
          const Surface& surface = *hit.p->surface;
          Eigen::Vector3f colour = albedo.cwiseProduct(surface.tint);
          if (surface.lit) {
            // Lighting varies slowly: one irradiance per surface per pixel.
            if (hit.p != shaded_surface) {
              shaded_surface = hit.p;
              shaded_light = static_cast<float>(Irradiance(scene, *hit.p, point, ray));
            }
            colour = shaded_light * colour.cwiseProduct(scene.lighting.tint);
          }
          sum += colour;
        }
      }
      sum /= static_cast<float>(n * n);
      row[x] = cv::Vec3f(sum[0], sum[1], sum[2]);
      // Depth and label at the pixel centre.
      const Eigen::Vector3d centre_ray_cam = RayThroughPixel(k, Eigen::Vector2d(x, y));
      const Hit centre = cast(floor_from_cam_r * centre_ray_cam);
      const bool hit = centre.p != nullptr && centre.lambda * centre_ray_cam.z() >= options.near_m;
      depth_row[x] = hit ? static_cast<float>(centre.lambda * centre_ray_cam.z()) : 0.0f;
      label_row[x] =
          hit ? static_cast<uint16_t>(std::clamp(centre.p->surface->label, 0, 65535)) : uint16_t{0};
      id_row[x] = hit ? centre.p->id : uint16_t{0};
    }
  }
  return out;
}

}  // namespace camnav::sim
