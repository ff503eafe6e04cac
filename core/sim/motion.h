// How things move in a synthetic scene: a phone carried along waypoints (with walking bob and
// hand shake), and people walking the landmark graph, drawn as textured cut-outs.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/geometry/rigid3.h"
#include "core/sim/scene.h"

namespace camnav::sim {

struct PhoneWalk {
  std::vector<Eigen::Vector2d> waypoints;  // floor points, at least two
  double speed_mps = 1.2;
  double fps = 10.0;
  double height_m = 1.45;    // camera height above the floor
  double pitch_deg = 5.0;    // positive looks down
  double shake_deg = 0.6;    // amplitude of the hand's slow wobble in yaw, pitch and roll
  double bob_m = 0.02;       // vertical bob at the step frequency
  double lookahead_m = 1.0;  // the phone faces the path point this far ahead
  // When set, the user first stands at the first waypoint pointing the phone at this point (a
  // sign, as the app asks) for look_first_s, then turns to the way ahead over look_turn_s, and
  // walks.
  std::optional<Eigen::Vector3d> look_first_at_in_floor;
  double look_first_s = 2.0;
  double look_turn_s = 1.0;

  std::optional<std::string> Check() const;
};

struct PhonePose {
  double t = 0.0;
  Eigen::Vector3d position_in_floor = Eigen::Vector3d::Zero();
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
  double distance_m = 0.0;  // walked so far
  Rigid3d cam_from_floor;
};

double PolylineLength(const std::vector<Eigen::Vector2d>& points);
// The point at arc length `s` (clamped), and the unit direction of travel there.
Eigen::Vector2d PointAlong(const std::vector<Eigen::Vector2d>& points, double s,
                           Eigen::Vector2d* direction = nullptr);

// The walker's steps a second (the walking bob's frequency): 1.8 at 1.2 m/s, in proportion.
double StepHz(const PhoneWalk& walk);

// One pose per frame from the first waypoint to the last. Deterministic for a seed.
std::vector<PhonePose> SamplePhoneWalk(const PhoneWalk& walk, uint64_t seed);

// A phone pose from position and angles (building-format conventions).
PhonePose MakePhonePose(const Eigen::Vector3d& position_in_floor, double yaw_deg, double pitch_deg,
                        double roll_deg);

struct Person {
  std::vector<Eigen::Vector2d> path;  // walked at `speed`, back and forth
  double speed_mps = 1.1;
  double height_m = 1.75;
  double width_m = 0.5;
  double start_offset_m = 0.0;
  int label = 1;  // > 0, unique per person: the ground-truth mask value
};

// `count` people walking random routes over the landmark graph of `floor`.
std::vector<Person> RandomPeople(const Building& building, size_t floor, int count,
                                 double speed_mps, uint64_t seed);

// Where a person is at time t (metres on the floor), and which way they walk.
Eigen::Vector2d PersonPosition(const Person& person, double t, Eigen::Vector2d* direction);

// The person as two crossed vertical cut-outs (visible from every side), at time t.
std::vector<Surface> PersonSurfaces(const Person& person, double t,
                                    const std::shared_ptr<const Texture>& texture);

// The two cut-outs of a person of `height_m` and `width_m` standing at `at` (metres on the
// floor) and walking along the unit `direction`: one across the walking direction, one along
// it. Geometry only (no texture, label 0).
std::vector<Surface> PersonCutouts(const Eigen::Vector2d& at, const Eigen::Vector2d& direction,
                                   double height_m, double width_m);

// An 8-bit alpha mask of a standing person (head, torso, arms, legs), width x height pixels.
cv::Mat PersonSilhouette(int width_px, int height_px);

}  // namespace camnav::sim
