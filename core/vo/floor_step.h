// The length of a step that two views give only up to scale (the rotation between them and the
// direction of travel), from the floor under the phone. Each match is triangulated with a step
// of 1; the points on the floor then lie at one height h below the first camera, which in truth
// is `height_m` above the floor (known from the last pose), so the step is height_m / h. The
// floor is told from walls and furniture as the largest group of rays well below the horizon
// that agree on h. Scale recovery from the ground plane, as in monocular odometry for cars.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace camnav {

struct FloorStepOptions {
  // Only rays at least this far below the horizon (in the first view) can see the floor.
  double min_below_horizon_deg = 12.0;
  // A point needs this much parallax between the two views to give its height.
  double min_parallax_deg = 0.4;
  // The floor: points whose heights agree within this share of each other, at least
  // min_points of them and at least min_share of the rays below the horizon.
  double height_tolerance = 0.08;
  int min_points = 20;
  double min_share = 0.25;
  // A phone held lower than this gives no step (the height would be mostly its error).
  double min_height_m = 0.3;

  std::optional<std::string> Check() const;
};

struct FloorStep {
  double step_m = 0.0;
  int floor_points = 0;  // matches taken as floor
  int candidates = 0;    // matches below the horizon with enough parallax
};

// `before` and `now` are unit rays of the same matches in the two views; `now_from_before` and
// the unit `direction_in_now` are the relative pose (x_now = R x_before + s t); `down_in_before`
// is the unit gravity direction in the first view and `height_m` the first camera's height
// above the floor. Nothing when the floor is not seen well enough.
std::optional<FloorStep> StepFromFloor(const std::vector<Eigen::Vector3d>& before,
                                       const std::vector<Eigen::Vector3d>& now,
                                       const Eigen::Matrix3d& now_from_before,
                                       const Eigen::Vector3d& direction_in_now,
                                       const Eigen::Vector3d& down_in_before, double height_m,
                                       const FloorStepOptions& options = {});

// Of heights below a camera (metres; those <= 0 never belong), the largest group within
// `tolerance` (a share) of each other; of groups as large, the lowest: the floor is under every
// wall and table. The indices of its members, in no order.
std::vector<size_t> FloorGroup(const std::vector<double>& heights_m, double tolerance);

}  // namespace camnav
