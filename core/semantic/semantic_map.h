// The semantic map (iSAT section 5.3): the tracker's map points on the floorplan, each labelled
// with the area under it. iSAT's eq. 14 maps a point from its SLAM frame to the floorplan
// (p = r R_f M_p P + t_OA); camnav's map points are already metric and in the floor frame, so
// their floor position is their (x, y). A point on a wall lies on the boundary between two
// areas: it is labelled with the area it was seen from (the point moved a little towards the
// camera that saw it), and a point that its triangulation's errors put behind a wall is taken
// back to that wall (no camera sees through one).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/building/building.h"

namespace camnav {

struct SemanticMapOptions {
  double view_side_m = 0.10;  // how far towards its camera a point is moved before labelling
  size_t max_points = 20000;  // per map; more are not added (and counted)
  // Points farther than this from the camera that made them are left out: their depth is too
  // uncertain to say which area they are in (over the walks suite, labels of points within
  // 10 m are right 94 % of the time, of all points 89 %).
  double max_range_m = 10.0;
  // So are points whose depth is known to worse than this (SemanticPoint::depth_sigma_m): a
  // point 8 m away seen over 2 degrees of parallax (0.44 m) may be in the next shop. Over the
  // walks suite this keeps 68-70 % of the points, and their labels are right 95.2-96.1 % of the
  // time against 94.5-94.9 % (README, "The semantic map", has the other bounds measured).
  double max_depth_sigma_m = 0.25;
  // And so are points made where the track knew its own place to worse than this
  // (SemanticPoint::seen_from_sigma_m): a map started again from where a lost user was last
  // placed is off by the steps walked unseen, and its points with it. Over the walks suite this
  // leaves out 47 and 57 such points (seeds 1 and 2), and 14-31 of stand A to stand B's and 5 of
  // lobby to meeting room's (a drifting track), whose labels stay as they were to 0.04 % (README,
  // "A map lost with no points, started again").
  double max_seen_from_sigma_m = 0.75;
  // And so are points whose camera the fixes' corrections have moved farther than this from where
  // the track placed it (SemanticPoint::seen_from_shift_m): the map there has been turned about a
  // far camera, not corrected. Over the walks suite 1,091 of 20,027 points are beyond 3 m, and
  // 84 % of their labels are right, against 96-99 % for each band of shifts below it (the walk
  // evaluation has the figures with and without the bound).
  double max_seen_from_shift_m = 3.0;

  std::optional<std::string> Check() const;
};

struct SemanticPoint {
  size_t floor = 0;
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();
  Eigen::Vector3d seen_from_in_floor = Eigen::Vector3d::Zero();  // a camera centre that saw it
  std::optional<size_t> area;                                    // none: outside every area
  // The observation it was made from: that frame's capture time and the pixel (for scoring a
  // rendered walk against its truth).
  double seen_t_s = 0.0;
  Eigen::Vector2d seen_pixel = Eigen::Vector2d::Zero();
  // One pixel's worth of its depth's uncertainty (MapPointView); 0: not known, not checked.
  double depth_sigma_m = 0.0;
  // The horizontal position uncertainty (1 sigma) of the camera that made it
  // (MapPointView::seen_from_sigma_m); 0: not known, not checked.
  double seen_from_sigma_m = 0.0;
  // How far the map has moved that camera from where the track placed it
  // (MapPointView::seen_from_shift_m); 0: not known, not checked.
  double seen_from_shift_m = 0.0;
};

// The area of `point_in_floor` on `floor`, seen from `seen_from_in_floor`.
std::optional<size_t> LabelPoint(const Building& building, size_t floor,
                                 const Eigen::Vector3d& point_in_floor,
                                 const Eigen::Vector3d& seen_from_in_floor, double view_side_m);

struct AreaCount {
  std::optional<size_t> area;  // none: the points outside every area
  size_t points = 0;
};

// One session's (or one building's) labelled points, by the tracker's point id.
class SemanticMap {
 public:
  SemanticMap(const Building& building, SemanticMapOptions options = {});

  // Adds point `id`, or moves it (a bundle adjustment refined it) and labels it again. False
  // when the map is full and the point is new, or when the point is beyond max_range_m of the
  // camera that made it, its depth_sigma_m is over max_depth_sigma_m or its seen_from_sigma_m
  // over max_seen_from_sigma_m (then it is also taken
  // out of the map).
  bool Upsert(int64_t id, SemanticPoint point);

  const std::map<int64_t, SemanticPoint>& points() const { return points_; }
  size_t refused() const { return refused_; }
  // Points per area of `floor` (only areas with points; the unlabelled ones last, if any).
  std::vector<AreaCount> Counts(size_t floor) const;

 private:
  const Building* building_;
  SemanticMapOptions options_;
  std::map<int64_t, SemanticPoint> points_;
  size_t refused_ = 0;
};

}  // namespace camnav
