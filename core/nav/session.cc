#include "core/nav/session.h"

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
  if (!(hold_s >= 0 && std::isfinite(hold_s))) return "hold_s must be >= 0";
  return std::nullopt;
}

Session::Session(std::shared_ptr<const Building> building, std::shared_ptr<const RouteGraph> graph,
                 const Intrinsics& phone, SessionOptions options)
    : building_(std::move(building)),
      graph_(std::move(graph)),
      phone_(phone),
      options_(std::move(options)) {}

std::optional<std::string> Session::SetDestination(std::string_view query) {
  const Destination d = FindDestination(*building_, query);
  if (!d.landmark) return UnknownPlaceMessage(query, d);
  destination_ = d.landmark;
  guide_ =
      std::make_unique<Guide>(*building_, *graph_, *d.landmark, options_.route, options_.guidance);
  arrived_ = false;
  return std::nullopt;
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
  } else if (!cameras.empty()) {
    PhoneFix located = LocatePhoneImage(*building_, frame.image, phone_, cameras,
                                        frame.gravity_in_phone, options_.method, options_.locate);
    u.features_ms = located.features_ms;
    u.locate_ms = located.locate_ms;
    u.fix = std::move(located.fix);
    if (u.fix->ok) {
      last_fix_ = *u.fix;
      last_fix_t_s_ = frame.t_s;
    }
  }
  if (last_fix_ && frame.t_s - last_fix_t_s_ <= options_.hold_s) {
    u.state = NavState::kTracking;
    u.floor = last_fix_->floor;
    u.position = last_fix_->position_in_floor.head<2>();
    u.heading_deg = last_fix_->heading_deg;
    u.area = building_->AreaAt(*u.floor, *u.position);
    const Eigen::Matrix2d c = last_fix_->position_covariance.topLeftCorner<2, 2>();
    u.position_sigma_m = std::sqrt(std::max(0.0, c.trace()));
    u.since_fix_s = std::max(0.0, frame.t_s - last_fix_t_s_);
  } else {
    u.state = last_fix_ ? NavState::kLost : NavState::kLocating;
  }
  AddGuidance(u);
  return u;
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
