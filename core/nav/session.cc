#include "core/nav/session.h"

#include <algorithm>
#include <cmath>

#include "core/locate/locate.h"

namespace camnav {

const char* NavStateName(NavState state) {
  switch (state) {
    case NavState::kLocating:
      return "locating";
    case NavState::kTracking:
      return "tracking";
    case NavState::kLost:
      return "lost";
    case NavState::kArrived:
      return "arrived";
  }
  return "locating";
}

std::optional<std::string> SessionOptions::Check() const {
  if (auto e = locate.Check()) return "locate: " + *e;
  if (auto e = guidance.Check()) return "guidance: " + *e;
  if (auto e = tracker.Check()) return "tracker: " + *e;
  if (!(hold_s >= 0 && std::isfinite(hold_s))) return "hold_s must be >= 0";
  if (auto e = steps.Check()) return "steps: " + *e;
  if (!(steps_pull_per_s > 0 && std::isfinite(steps_pull_per_s))) {
    return "steps_pull_per_s must be > 0";
  }
  if (!(steps_within_sigmas > 0 && std::isfinite(steps_within_sigmas))) {
    return "steps_within_sigmas must be > 0";
  }
  if (!(steps_jump_sigmas == 0 ||
        (steps_jump_sigmas > steps_within_sigmas && std::isfinite(steps_jump_sigmas)))) {
    return "steps_jump_sigmas must be 0 or more than steps_within_sigmas";
  }
  if (!(steps_max_sigma_m >= 0 && std::isfinite(steps_max_sigma_m))) {
    return "steps_max_sigma_m must be >= 0";
  }
  if (auto e = semantic.Check()) return "semantic: " + *e;
  if (semantic_min_observations < 2) return "semantic_min_observations must be >= 2";
  if (odometry_min_features < 0) return "odometry_min_features must be >= 0";
  if (!(locate_interval_s >= 0 && std::isfinite(locate_interval_s))) {
    return "locate_interval_s must be >= 0";
  }
  if (!(poi_view_margin >= 0 && poi_view_margin <= 10)) return "poi_view_margin must be in [0, 10]";
  if (!(poi_view_range_m > 0 && std::isfinite(poi_view_range_m))) {
    return "poi_view_range_m must be > 0";
  }
  return std::nullopt;
}

Session::Session(std::shared_ptr<const Building> building, std::shared_ptr<const RouteGraph> graph,
                 const Intrinsics& phone, SessionOptions options)
    : building_(std::move(building)),
      graph_(std::move(graph)),
      phone_(phone),
      options_(std::move(options)),
      tracker_(phone_, options_.tracker),
      steps_(options_.steps),
      semantic_(*building_, options_.semantic) {}

std::optional<std::string> Session::SetDestination(std::string_view query) {
  const Destination d = FindDestination(*building_, query);
  if (!d.landmark) return UnknownPlaceMessage(query, d);
  destination_ = d.landmark;
  guide_ =
      std::make_unique<Guide>(*building_, *graph_, *d.landmark, options_.route, options_.guidance);
  arrived_ = false;
  return std::nullopt;
}

std::vector<bool> CamerasWithPoisInView(const Building& building, const Intrinsics& phone,
                                        size_t floor, const Rigid3d& cam_from_floor, double margin,
                                        double range_m) {
  const Eigen::Vector3d centre = CentreInFloor(cam_from_floor);
  const double margin_x = margin * phone.width;
  const double margin_y = margin * phone.height;
  std::vector<bool> out(building.cameras().size(), false);
  for (const Poi& poi : building.pois()) {
    if (poi.floor != floor || poi.views.empty()) continue;
    const Eigen::Vector3d to_phone = centre - poi.position_in_floor;
    const double range = to_phone.norm();
    if (range > range_m || range < 1e-6) continue;
    if (poi.plane && poi.plane->normal_in_floor.dot(to_phone) <= 0) continue;
    const Eigen::Vector3d in_cam = cam_from_floor * poi.position_in_floor;
    if (in_cam.z() <= 0.1) continue;
    const double x = phone.fx * in_cam.x() / in_cam.z() + phone.cx;
    const double y = phone.fy * in_cam.y() / in_cam.z() + phone.cy;
    if (x < -margin_x || x > phone.width + margin_x || y < -margin_y ||
        y > phone.height + margin_y) {
      continue;
    }
    // The POI hangs on a wall: look from a little in front of it.
    const Eigen::Vector3d near_poi =
        poi.position_in_floor + to_phone * (std::min(0.2, range) / range);
    if (building.WallBetween(floor, near_poi.head<2>(), centre.head<2>())) continue;
    for (const PoiView& v : poi.views) out[v.camera] = true;
  }
  return out;
}

bool MapTracked(const TrackResult& r, int min_tracked, bool map_initialized) {
  return r.ok && !r.bridged && !r.fix_disagreed && r.source != PoseSource::kRelocalized &&
         r.tracked >= min_tracked && map_initialized;
}

NavUpdate Session::Process(const PhoneFrame& frame, const FrameRefs& cameras) {
  NavUpdate u;
  u.frame = frames_++;
  u.t_s = frame.t_s;
  if (frame.image.cols != phone_.width || frame.image.rows != phone_.height) {
    u.fix = FailedFix(LocateMethodName(options_.method), "BAD_INPUT",
                      "the phone frame is " + std::to_string(frame.image.cols) + "x" +
                          std::to_string(frame.image.rows) + ", its intrinsics say " +
                          std::to_string(phone_.width) + "x" + std::to_string(phone_.height));
  } else {
    // The odometry's features: the localization's, or again at lower BRISK thresholds when
    // those are too few.
    FeatureOptions odometry_features = options_.locate.phone_features;
    odometry_features.min_features = options_.odometry_min_features;
    FrameRefs tried = cameras;
    if (map_tracks_ && known_ && last_locate_t_s_ && frame.t_s >= *last_locate_t_s_ &&
        frame.t_s - *last_locate_t_s_ < options_.locate_interval_s) {
      const std::vector<bool> in_view =
          CamerasWithPoisInView(*building_, phone_, known_->floor, known_->cam_from_floor,
                                options_.poi_view_margin, options_.poi_view_range_m);
      std::erase_if(tried, [&](const CameraFrameFeatures* c) {
        return c->camera >= in_view.size() || !in_view[c->camera];
      });
    }
    // The phone's attitude, when it sends a valid one (a lost map can start again only with it).
    std::optional<Eigen::Quaterniond> ref_from_cam;
    if (frame.attitude && !CheckAttitude(frame.attitude)) {
      const Eigen::Vector4d& q = *frame.attitude;
      ref_from_cam = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
    }
    const bool odometry_uses_features =
        options_.odometry && tracker_.UsesFeatures(frame.t_s, ref_from_cam.has_value());
    Features features;
    if (!tried.empty()) {
      PhoneFix located = LocatePhoneImage(*building_, frame.image, phone_, tried,
                                          frame.gravity_in_phone, options_.method, options_.locate);
      if (tried.size() == cameras.size()) last_locate_t_s_ = frame.t_s;
      u.cameras_tried = static_cast<int>(tried.size());
      u.features_ms = located.features_ms;
      u.locate_ms = located.locate_ms;
      u.fix = std::move(located.fix);
      features = std::move(located.features);
      // Only when the odometry will use them: a map to track, or a fix to start one.
      if (options_.odometry && features.type == FeatureType::kBrisk &&
          static_cast<int>(features.size()) < options_.odometry_min_features &&
          ((u.fix && u.fix->ok) || odometry_uses_features)) {
        Lap lap;
        odometry_features.brisk_threshold =
            std::max(odometry_features.brisk_min_threshold, odometry_features.brisk_threshold / 2);
        features = ExtractFeatures(frame.image, odometry_features);
        u.features_ms += lap();
      }
    } else if (odometry_uses_features) {
      // Only the map can place the frame (no cameras, or none that sees a POI in view).
      Lap lap;
      features = ExtractFeatures(frame.image, odometry_features);
      u.features_ms = lap();
    }
    const Fix* fix = u.fix && u.fix->ok ? &*u.fix : nullptr;
    if (fix) last_fix_t_s_ = frame.t_s;
    if (options_.odometry) {
      const std::optional<Eigen::Vector3d> gravity =
          CheckGravity(frame.gravity_in_phone) ? std::nullopt : frame.gravity_in_phone;
      const bool use_steps = options_.use_steps;
      if (use_steps) steps_.Advance(frame.t_s, frame.steps, ref_from_cam);
      TrackResult tr = tracker_.Track(features, frame.t_s, gravity, fix, ref_from_cam);
      u.track_ms = tr.track_ms;
      u.tracked_points = tr.tracked;
      map_tracks_ = MapTracked(tr, options_.tracker.min_tracked, tracker_.initialized());
      if (use_steps) PullTowardsSteps(frame.t_s, ref_from_cam, tr, u);
      if (tr.ok) {
        known_ = Known{tr.floor, tr.cam_from_floor, tr.position_in_floor, tr.position_covariance,
                       frame.t_s};
        u.source = PoseSourceName(tr.source);
      }
    } else if (fix) {
      known_ = Known{fix->floor, fix->cam_from_floor, fix->position_in_floor,
                     fix->position_covariance, frame.t_s};
      u.source = "fix";
    }
  }
  if (known_ && frame.t_s - known_->t_s <= options_.hold_s) {
    if (u.source.empty()) u.source = "held";
    u.state = NavState::kTracking;
    u.floor = known_->floor;
    u.position = known_->position_in_floor.head<2>();
    u.heading_deg = HeadingDeg(known_->cam_from_floor);
    u.area = building_->AreaAt(*u.floor, *u.position);
    const Eigen::Matrix2d c = known_->position_covariance.topLeftCorner<2, 2>();
    u.position_sigma_m = std::sqrt(std::max(0.0, c.trace()));
    u.since_fix_s = last_fix_t_s_ ? std::max(0.0, frame.t_s - *last_fix_t_s_) : 0.0;
  } else {
    u.source.clear();
    u.state = known_ ? NavState::kLost : NavState::kLocating;
  }
  AddGuidance(u);
  last_frame_t_s_ = frame.t_s;
  return u;
}

void Session::PullTowardsSteps(double t_s, const std::optional<Eigen::Quaterniond>& ref_from_cam,
                               TrackResult& tr, NavUpdate& u) {
  if (tr.ok && known_ && tr.floor != known_->floor) {
    steps_.Unanchor();
    steps_offset_in_floor_.setZero();
  }
  // Where the steps carry on from: this frame, once it is where it is shown.
  const auto carry_from_here = [&] {
    const std::optional<Eigen::Vector2d> at = steps_.Position();
    if (!at) {
      steps_from_.reset();
      return;
    }
    steps_from_ = StepsFrom{
        tr.position_in_floor.head<2>(),
        std::sqrt(std::max(0.0, tr.position_covariance.topLeftCorner<2, 2>().trace()) / 2), *at,
        steps_.carried_m()};
  };
  if (tr.ok && tr.source == PoseSource::kFix) {
    steps_offset_in_floor_.setZero();
    steps_.Anchor(t_s, tr.cam_from_floor, ref_from_cam);
    carry_from_here();
    return;
  }
  if (options_.steps_measured_by_map && map_tracks_) steps_.Measure(t_s, tr.cam_from_floor);
  const auto move = [&tr](const Eigen::Vector2d& by) {
    tr.position_in_floor.head<2>() += by;
    tr.cam_from_floor = CamFromFloor(tr.cam_from_floor.rotation, tr.position_in_floor);
  };
  if (tr.ok) move(steps_offset_in_floor_);
  const std::optional<Eigen::Vector2d> by_steps = steps_.Position();
  const double steps_sigma = steps_.SigmaM();
  if (tr.ok) {
    // Pulled only by a length the fixes measured (SessionOptions::steps_once_measured): only
    // the gap beyond what the two may be off by together is pulled in, a share a second; so far
    // apart that the odometry went wrong, all of it at once.
    if (by_steps && (!options_.steps_once_measured || steps_.step_length_fixed())) {
      const Eigen::Vector2d gap = *by_steps - tr.position_in_floor.head<2>();
      const double sigma = std::sqrt(tr.position_covariance.topLeftCorner<2, 2>().trace() +
                                     steps_sigma * steps_sigma);
      const double within = options_.steps_within_sigmas * sigma;
      const double apart = gap.norm();
      if (apart > within) {
        const double dt = last_frame_t_s_ ? std::max(0.0, t_s - *last_frame_t_s_) : 0.0;
        const bool jump =
            options_.steps_jump_sigmas > 0 && apart > options_.steps_jump_sigmas * sigma;
        const double share = jump ? 1.0 : 1.0 - std::exp(-options_.steps_pull_per_s * dt);
        const Eigen::Vector2d pulled = share * (apart - within) / apart * gap;
        steps_offset_in_floor_ += pulled;
        move(pulled);
      }
    }
    carry_from_here();
    return;
  }
  // Nothing else placed the frame: the steps do, for a while. Either from the last fix, or on
  // from the last frame that was placed by the way they went since, whichever is the more
  // certain: the fix's, unless the map was placing the user better than the steps.
  if (!by_steps || (options_.steps_once_measured && !steps_.step_length_measured()) || !known_ ||
      !ref_from_cam) {
    return;
  }
  std::optional<Eigen::Vector2d> carried_to;
  double sigma = options_.steps_max_sigma_m;
  if (steps_sigma <= sigma) {
    carried_to = *by_steps;
    sigma = steps_sigma;
  }
  if (steps_from_) {
    const double carried_sigma = steps_.SigmaSinceM(steps_from_->carried_m);
    const double on_sigma = std::hypot(steps_from_->sigma_m, carried_sigma);
    if (carried_sigma <= options_.steps_max_sigma_m && (!carried_to || on_sigma < sigma)) {
      carried_to = steps_from_->position_in_floor + (*by_steps - steps_from_->by_steps);
      sigma = on_sigma;
    }
  }
  if (!carried_to) return;
  const std::optional<Eigen::Matrix3d> floor_from_cam = steps_.FloorFromCam(t_s, *ref_from_cam);
  if (!floor_from_cam) return;
  const Eigen::Vector3d centre(carried_to->x(), carried_to->y(), known_->position_in_floor.z());
  const double variance = sigma * sigma;
  known_ = Known{known_->floor, CamFromFloor(floor_from_cam->transpose(), centre), centre,
                 Eigen::Vector3d(variance, variance, 0.0).asDiagonal(), t_s};
  u.source = "steps";
}

MaintenanceStats Session::Maintain() {
  if (!options_.odometry) return MaintenanceStats{};
  const bool needed = tracker_.NeedsMaintenance();
  MaintenanceStats stats = tracker_.Maintain();
  if (needed && known_) {
    for (const MapPointView& p : tracker_.MaturePoints(options_.semantic_min_observations)) {
      semantic_.Upsert(
          p.id, {known_->floor, p.position_in_floor, p.seen_from_in_floor, std::nullopt, p.seen_t_s,
                 p.seen_pixel, p.depth_sigma_m, p.seen_from_sigma_m, p.seen_from_shift_m});
    }
  }
  return stats;
}

void Session::AddGuidance(NavUpdate& u) {
  if (!guide_) return;
  if (u.position) {
    u.guidance = guide_->Update(*u.floor, *u.position);
    if (u.guidance->state == "arrived") arrived_ = true;
    for (const RoutePoint& p : u.guidance->ahead) {
      if (p.floor == *u.floor) u.route.push_back(p.position);
    }
  }
  // Arrival holds until the destination changes, also when the position is no longer known.
  if (arrived_) u.state = NavState::kArrived;
}

}  // namespace camnav
