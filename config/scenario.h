// Scenario files (camnav.scenario/1, docs/scenario-format.md): a building plus what only the
// simulator needs (textures, the phone, walks and poses, nuisances). Loaded with every problem
// reported at its JSON pointer.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "config/problem.h"
#include "core/geometry/camera.h"
#include "core/sim/motion.h"
#include "core/sim/nuisance.h"

namespace camnav::config {

// Where Debian's opencv-doc package keeps its sample images ("opencv:NAME" in scenarios).
inline constexpr const char* kOpenCvSampleDir = "/usr/share/doc/opencv-doc/examples/data";

struct DaySpec {
  double ambient = 0.35;
  double light_scale = 1.0;
  Eigen::Vector3f tint = Eigen::Vector3f::Ones();  // BGR
  double exposure = 1.0;                           // on top of each camera's own
};

struct SequenceSpec {
  enum class Kind { kWalk, kPose };
  std::string id;
  Kind kind = Kind::kWalk;
  sim::PhoneWalk walk;  // kWalk
  // kPose, explicit: position and angles; or relative to a POI: placed `distance_m` from it
  // (horizontally), `angle_deg` off its normal, at `height_m`, looking at its centre.
  std::optional<Eigen::Vector3d> position;
  double yaw_deg = 0.0, pitch_deg = 0.0, roll_deg = 0.0;
  std::string poi;
  double distance_m = 5.0, angle_deg = 0.0, height_m = 1.5;
  size_t day = 0;
  std::string to;       // destination, for navigation scoring
  std::string look_at;  // kWalk: a POI the user points the phone at before walking
};

struct ScenarioSpec {
  std::string path;  // the scenario file
  std::string name;
  std::string building_path;  // resolved
  std::string floor;          // empty: the first floor
  uint64_t seed = 1;
  // Texture files, resolved; empty strings mean the built-in procedural texture.
  std::string wall_texture, floor_texture, ceiling_texture;
  std::map<std::string, std::string> poi_textures;  // POI id -> file; absent: a drawn sign
  std::vector<std::string> poster_textures;
  int posters = 0;  // decorative posters placed on walls at random
  std::vector<std::string> people_textures;
  int people = 0;
  double people_speed_mps = 1.1;
  Intrinsics phone;
  sim::CameraResponse phone_response;
  int jpeg_quality = 90;
  double exposure_time_s = 0.01;  // motion blur = image motion during this time
  // Standard deviation (m/s^2, per axis) of the simulated accelerometer's gravity readings.
  double gravity_noise = 0.05;
  // The simulated attitude (the phone's orientation from its gyroscope, against a reference of
  // arbitrary heading): white noise per reading (degrees per axis), a heading drift of up to
  // this many degrees a second (its rate drawn per walk), and a lag of up to attitude_lag_s
  // behind the frame (drawn per reading).
  double attitude_noise_deg = 0.1;
  double attitude_drift_deg_s = 0.5;
  double attitude_lag_s = 0.02;
  // The simulated pedometer: a step counted at each of the walker's steps (the walking bob's
  // period), each missed with probability step_miss_share, counted step_jitter_s late or early
  // (1 sigma) and up to step_latency_s late (drawn per step), and while the user stands, false
  // steps at false_steps_per_s.
  double step_miss_share = 0.03;
  double step_jitter_s = 0.04;
  double step_latency_s = 0.2;
  double false_steps_per_s = 0.1;
  double camera_fps = 0.0;  // 0: each camera's fps from the building file
  sim::CameraResponse camera_response;
  int samples_per_axis = 2;
  std::vector<DaySpec> days{DaySpec{}};
  std::vector<SequenceSpec> sequences;
};

struct ScenarioLoad {
  std::optional<ScenarioSpec> scenario;
  std::vector<Problem> errors;
  std::vector<Problem> warnings;
};

ScenarioLoad LoadScenarioFile(const std::string& path);

}  // namespace camnav::config
