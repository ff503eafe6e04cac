// One user's navigation session: phone frames in, one NavUpdate out per frame. The daemon's
// WebSocket sessions and `camnav replay` both run this, so that what a user sees live is what
// replay shows offline.
//
// States (docs/interfaces.md): locating until the first fix; tracking while the position is
// known; lost when it no longer is; arrived within GuidanceOptions::arrive_m of the destination.
// Between fixes the position is the last fix's, trusted for SessionOptions::hold_s.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "core/building/building.h"
#include "core/locate/camera_frame.h"
#include "core/locate/fix.h"
#include "core/route/guide.h"
#include "core/route/route.h"

namespace camnav {

enum class NavState { kLocating, kTracking, kLost, kArrived };
const char* NavStateName(NavState state);  // locating, tracking, lost, arrived

struct SessionOptions {
  LocateMethod method = LocateMethod::kAuto;
  LocateOptions locate;
  RouteOptions route;
  GuidanceOptions guidance;
  // After a fix the position is trusted for this long without another; then the user is lost.
  double hold_s = 3.0;

  std::optional<std::string> Check() const;
};

// What a phone sends with one frame.
struct PhoneFrame {
  double t_s = 0.0;  // capture time, seconds (any origin, increasing)
  cv::Mat image;     // BGR or grey, of the session's intrinsics' size
  std::optional<Eigen::Vector3d> gravity_in_phone;  // m/s^2, the phone camera's axes
};

struct NavUpdate {
  int64_t frame = 0;  // the session's count of processed frames, from 0
  double t_s = 0.0;
  NavState state = NavState::kLocating;
  // Known while tracking or arrived.
  std::optional<size_t> floor;
  std::optional<Eigen::Vector2d> position;  // the phone on the floor, metres
  std::optional<double> heading_deg;
  std::optional<size_t> area;
  double position_sigma_m = 0.0;  // 1 sigma of the position on the floor
  double since_fix_s = 0.0;       // age of the fix the position comes from

  // This frame's localization, when it was tried.
  std::optional<Fix> fix;
  // Guidance, when a destination is set and the position is known.
  std::optional<Guidance> guidance;
  std::vector<Eigen::Vector2d> route;  // the remaining route on the floor, from the user
  double features_ms = 0.0;            // the phone frame's features
  double locate_ms = 0.0;              // matching, pose, checks
};

class Session {
 public:
  // `graph` must be the building's (shared by all sessions of one building version).
  Session(std::shared_ptr<const Building> building, std::shared_ptr<const RouteGraph> graph,
          const Intrinsics& phone, SessionOptions options);

  // A destination by landmark id, area id or name (FindDestination). An error naming the
  // closest names when nothing matches; the previous destination is then kept.
  std::optional<std::string> SetDestination(std::string_view query);
  std::optional<size_t> destination() const { return destination_; }

  // `cameras` are the cameras' current frames (what each offers, PrepareCameraFrame). A frame of
  // the wrong size is refused as BAD_INPUT in the update's fix; the session goes on.
  NavUpdate Process(const PhoneFrame& frame, const FrameRefs& cameras);

  const Building& building() const { return *building_; }
  const Intrinsics& intrinsics() const { return phone_; }
  int64_t frames() const { return frames_; }

 private:
  void AddGuidance(NavUpdate& update);

  std::shared_ptr<const Building> building_;
  std::shared_ptr<const RouteGraph> graph_;
  Intrinsics phone_;
  SessionOptions options_;
  std::optional<size_t> destination_;
  std::unique_ptr<Guide> guide_;
  int64_t frames_ = 0;
  bool arrived_ = false;
  // The last accepted fix.
  std::optional<Fix> last_fix_;
  double last_fix_t_s_ = 0.0;
};

}  // namespace camnav
