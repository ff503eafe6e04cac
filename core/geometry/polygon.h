// Planar polygon and polyline predicates on floor points (metres) or pixels.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace camnav {

using Polygon2d = std::vector<Eigen::Vector2d>;

// Signed area (positive when counter-clockwise in a y-up frame).
double SignedArea(const Polygon2d& polygon);

// Empty when `polygon` (implicitly closed, no repeated closing point) is simple: at least three
// vertices, non-zero area, no two edges touching except neighbours at their shared vertex.
// Otherwise says what is wrong, naming the vertex or edges.
std::optional<std::string> CheckSimplePolygon(const Polygon2d& polygon);

// Even-odd rule; points on the boundary count as inside.
bool PolygonContains(const Polygon2d& polygon, const Eigen::Vector2d& point);

// Distance from `point` to the polygon's boundary.
double DistanceToBoundary(const Polygon2d& polygon, const Eigen::Vector2d& point);

// True when the segments [a, b] and [c, d] cross at a point inside both (touching at an end
// or running along each other does not count).
bool SegmentsCross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                   const Eigen::Vector2d& d, double eps = 0.0);

// Distance from `point` to the segment [a, b].
double DistanceToSegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                         const Eigen::Vector2d& point);

}  // namespace camnav
