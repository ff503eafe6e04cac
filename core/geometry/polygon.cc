#include "core/geometry/polygon.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace camnav {
namespace {

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

bool OnSegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p,
               double eps) {
  return std::abs(Cross(a, b, p)) <= eps && p.x() >= std::min(a.x(), b.x()) - eps &&
         p.x() <= std::max(a.x(), b.x()) + eps && p.y() >= std::min(a.y(), b.y()) - eps &&
         p.y() <= std::max(a.y(), b.y()) + eps;
}

bool SegmentsIntersect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                       const Eigen::Vector2d& d, double eps) {
  if (SegmentsCross(a, b, c, d, eps)) return true;
  return OnSegment(c, d, a, eps) || OnSegment(c, d, b, eps) || OnSegment(a, b, c, eps) ||
         OnSegment(a, b, d, eps);
}

}  // namespace

bool SegmentsCross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                   const Eigen::Vector2d& d, double eps) {
  const double d1 = Cross(c, d, a);
  const double d2 = Cross(c, d, b);
  const double d3 = Cross(a, b, c);
  const double d4 = Cross(a, b, d);
  return ((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps)) &&
         ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps));
}

double SignedArea(const Polygon2d& polygon) {
  double twice = 0.0;
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    const auto& p = polygon[i];
    const auto& q = polygon[(i + 1) % n];
    twice += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * twice;
}

std::optional<std::string> CheckSimplePolygon(const Polygon2d& polygon) {
  const size_t n = polygon.size();
  if (n < 3) return "a polygon needs at least 3 points";
  for (const auto& p : polygon) {
    if (!p.allFinite()) return "coordinates must be finite";
  }
  double scale = 0.0;
  for (const auto& p : polygon) scale = std::max(scale, p.cwiseAbs().maxCoeff());
  const double eps = 1e-12 * std::max(1.0, scale * scale);
  for (size_t i = 0; i < n; ++i) {
    if ((polygon[i] - polygon[(i + 1) % n]).norm() <= 1e-9 * std::max(1.0, scale)) {
      return "points " + std::to_string(i) + " and " + std::to_string((i + 1) % n) + " coincide";
    }
  }
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      const auto& a = polygon[i];
      const auto& b = polygon[(i + 1) % n];
      const auto& c = polygon[j];
      const auto& d = polygon[(j + 1) % n];
      if (adjacent) {
        // Neighbours share one vertex; they must not fold back over each other.
        const auto& shared = (j == i + 1) ? b : a;
        const auto& other_first = (j == i + 1) ? a : b;
        const auto& other_second = (j == i + 1) ? d : c;
        if (std::abs(Cross(shared, other_first, other_second)) <= eps &&
            (other_first - shared).dot(other_second - shared) > 0.0) {
          return "edges " + std::to_string(i) + " and " + std::to_string(j) + " overlap";
        }
        continue;
      }
      if (SegmentsIntersect(a, b, c, d, eps)) {
        return "edges " + std::to_string(i) + " and " + std::to_string(j) + " cross";
      }
    }
  }
  if (std::abs(SignedArea(polygon)) <= eps) return "the polygon has zero area";
  return std::nullopt;
}

bool PolygonContains(const Polygon2d& polygon, const Eigen::Vector2d& point) {
  const size_t n = polygon.size();
  if (n < 3) return false;
  bool inside = false;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const auto& a = polygon[i];
    const auto& b = polygon[j];
    if (DistanceToSegment(a, b, point) <= 1e-9) return true;
    if ((a.y() > point.y()) != (b.y() > point.y())) {
      const double x_cross = a.x() + (point.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (point.x() < x_cross) inside = !inside;
    }
  }
  return inside;
}

double DistanceToSegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                         const Eigen::Vector2d& point) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0.0) return (point - a).norm();
  const double t = std::clamp((point - a).dot(ab) / len2, 0.0, 1.0);
  return (a + t * ab - point).norm();
}

double DistanceToBoundary(const Polygon2d& polygon, const Eigen::Vector2d& point) {
  double best = std::numeric_limits<double>::infinity();
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    best = std::min(best, DistanceToSegment(polygon[i], polygon[(i + 1) % n], point));
  }
  return best;
}

}  // namespace camnav
