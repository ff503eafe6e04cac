#include "core/vo/dead_reckoning.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/locate/fix.h"

namespace camnav {

std::optional<std::string> DeadReckoningOptions::Check() const {
  if (!(default_step_m >= min_step_m && default_step_m <= max_step_m)) {
    return "default_step_m must be within [min_step_m, max_step_m]";
  }
  if (!(default_step_share >= 0 && std::isfinite(default_step_share))) {
    return "default_step_share must be >= 0";
  }
  if (!(calibration_m > 0 && std::isfinite(calibration_m))) return "calibration_m must be > 0";
  if (!(calibration_window_s > 0 && std::isfinite(calibration_window_s))) {
    return "calibration_window_s must be > 0";
  }
  if (!(calibration_max_turn_deg > 0 && calibration_max_turn_deg <= 180)) {
    return "calibration_max_turn_deg must be in (0, 180]";
  }
  if (calibration_samples < 1) return "calibration_samples must be >= 1";
  if (!(calibration_min_steps >= 1 && std::isfinite(calibration_min_steps))) {
    return "calibration_min_steps must be >= 1";
  }
  if (!(min_step_m > 0 && min_step_m < max_step_m && std::isfinite(max_step_m))) {
    return "min_step_m and max_step_m must satisfy 0 < min_step_m < max_step_m";
  }
  if (cadence_steps < 1) return "cadence_steps must be >= 1";
  if (!(min_cadence_steps >= 1 && min_cadence_steps <= cadence_steps)) {
    return "min_cadence_steps must be within [1, cadence_steps]";
  }
  if (!(overdue_steps >= 1 && std::isfinite(overdue_steps))) {
    return "overdue_steps must be >= 1";
  }
  if (!(max_step_gap_s >= 0 && std::isfinite(max_step_gap_s))) {
    return "max_step_gap_s must be >= 0";
  }
  if (!(max_steps_per_s > 0 && std::isfinite(max_steps_per_s))) {
    return "max_steps_per_s must be > 0";
  }
  if (!(step_error_share >= 0 && std::isfinite(step_error_share))) {
    return "step_error_share must be >= 0";
  }
  if (!(count_phase_share >= 0 && std::isfinite(count_phase_share))) {
    return "count_phase_share must be >= 0";
  }
  if (auto e = heading.Check()) return "heading: " + *e;
  return std::nullopt;
}

DeadReckoning::DeadReckoning(DeadReckoningOptions options)
    : o_(options), heading_(options.heading) {}

std::optional<double> DeadReckoning::StepsAt(double t_s) const {
  if (counts_.empty()) return std::nullopt;
  const auto& [last_t, last_n] = counts_.back();
  if (!(t_s > last_t)) return last_n;
  // The cadence of the steps still going on: the last counts, each within max_step_gap_s of
  // the next, the first count not among them (it is not a step); at least min_cadence_steps
  // steps (a lone step, as one counted while the user stands, is no cadence).
  double run_t = last_t;
  double run_n = last_n;
  for (auto it = counts_.rbegin() + 1; it != counts_.rend(); ++it) {
    if (run_t - it->first > o_.max_step_gap_s || it->first <= first_count_t_) break;
    run_t = it->first;
    run_n = it->second;
  }
  const double steps = last_n - run_n;
  if (steps < o_.min_cadence_steps || !(last_t > run_t)) return last_n;
  const double cadence = steps / (last_t - run_t);
  // Ahead of the count by at most a step, until the next step is overdue: the user stopped,
  // and the count says where.
  const double since = t_s - last_t;
  if (cadence * since > o_.overdue_steps) return last_n;
  return last_n + std::min(1.0, cadence * since);
}

void DeadReckoning::Advance(double t_s, const std::optional<double>& steps,
                            const std::optional<Eigen::Quaterniond>& ref_from_cam) {
  if (steps && std::isfinite(*steps) && std::isfinite(t_s)) {
    if (!counts_.empty()) {
      const auto& [last_t, last_n] = counts_.back();
      const double dt = t_s - last_t;
      if (dt < 0 || *steps < last_n || *steps - last_n > 1.0 + o_.max_steps_per_s * dt) {
        // A pedometer that restarted, or a clock that went back: count again from here.
        counts_.clear();
        placed_.clear();
        last_steps_.reset();
        last_step_t_.reset();
      }
    }
    if (counts_.empty() || *steps != counts_.back().second) {
      // (The first count is not a step: the steps before it are of unknown time.)
      if (counts_.empty()) {
        first_count_t_ = t_s;
      } else {
        last_step_t_ = t_s;
      }
      counts_.emplace_back(t_s, *steps);
    }
    while (static_cast<int>(counts_.size()) > o_.cadence_steps + 1) counts_.pop_front();
  }
  // (Once the next step is overdue, the walked steps go back to the count: the cadence ran
  // ahead of a user who stopped.)
  const std::optional<double> now = steps ? StepsAt(t_s) : std::nullopt;
  if (position_) {
    // (One prediction gives both the heading and its uncertainty.)
    const std::optional<HeadingPrediction> heading =
        ref_from_cam ? heading_.Predict(t_s) : std::nullopt;
    if (!now || !last_steps_ || !heading) {
      // Steps that cannot be placed: the position is not known until the next fix.
      position_.reset();
    } else {
      const Eigen::Vector2d axis = heading->FloorFromCam(*ref_from_cam).col(2).head<2>();
      const double walked = (*now - *last_steps_) * step_length_m();
      if (axis.norm() < 0.3) {
        if (walked != 0) position_.reset();  // the phone looks at the floor: no heading
      } else {
        *position_ += walked * axis.normalized();
        carried_m_ += std::abs(walked);
      }
      heading_sigma_rad_ = heading->sigma_rad;
    }
  }
  last_steps_ = now;
}

void DeadReckoning::Anchor(double t_s, const Rigid3d& cam_from_floor,
                           const std::optional<Eigen::Quaterniond>& ref_from_cam) {
  if (ref_from_cam) heading_.Add(t_s, FloorFromRef(cam_from_floor.rotation, *ref_from_cam));
  const Eigen::Vector2d centre = CentreInFloor(cam_from_floor).head<2>();
  position_ = centre;
  carried_m_ = 0.0;
  heading_sigma_rad_ = 0.0;
  LearnStepLength(t_s, cam_from_floor, true);
}

void DeadReckoning::Measure(double t_s, const Rigid3d& cam_from_floor) {
  LearnStepLength(t_s, cam_from_floor, false);
}

void DeadReckoning::LearnStepLength(double t_s, const Rigid3d& cam_from_floor, bool fixed) {
  // The step length is measured between frames on which a step was counted (this frame's
  // Advance counted one): between two such, the count is the steps walked (elsewhere it is
  // short by a share of a step).
  if (last_step_t_ != t_s || counts_.empty()) return;
  const double counted = counts_.back().second;
  // The step length: the straight way from the oldest placed frame far enough back that faced
  // the same way (a fix's from a fix's alone: the fixes' samples are kept apart).
  const Eigen::Vector2d centre = CentreInFloor(cam_from_floor).head<2>();
  const double heading_deg = HeadingDeg(cam_from_floor);
  while (!placed_.empty() && t_s - placed_.front().t_s > o_.calibration_window_s) {
    placed_.pop_front();
  }
  std::deque<double>& samples = fixed ? fixed_samples_ : map_samples_;
  for (const Placed& a : placed_) {
    if (fixed && !a.fixed) continue;
    const double distance = (centre - a.centre).norm();
    if (distance < o_.calibration_m) break;
    if (std::abs(std::remainder(heading_deg - a.heading_deg, 360.0)) >
        o_.calibration_max_turn_deg) {
      continue;
    }
    const double steps = counted - a.steps;
    if (steps >= o_.calibration_min_steps) {
      const double length = distance / steps;
      if (length >= o_.min_step_m && length <= o_.max_step_m) {
        samples.push_back(length);
        while (static_cast<int>(samples.size()) > o_.calibration_samples) samples.pop_front();
      }
    }
    break;
  }
  placed_.push_back({t_s, centre, heading_deg, counted, fixed});
}

std::optional<Eigen::Vector2d> DeadReckoning::Position() const { return position_; }

double DeadReckoning::SigmaM() const { return SigmaSinceM(0.0); }

double DeadReckoning::SigmaSinceM(double carried_m) const {
  const double share = step_length_measured() ? o_.step_error_share : o_.default_step_share;
  const double walked = std::max(0.0, carried_m_ - carried_m);
  return std::hypot(walked * std::hypot(share, std::sin(heading_sigma_rad_)),
                    o_.count_phase_share * step_length_m());
}

std::optional<Eigen::Matrix3d> DeadReckoning::FloorFromCam(
    double t_s, const Eigen::Quaterniond& ref_from_cam) const {
  const std::optional<HeadingPrediction> p = heading_.Predict(t_s);
  if (!p) return std::nullopt;
  return p->FloorFromCam(ref_from_cam);
}

double DeadReckoning::step_length_m() const {
  const std::deque<double>& samples = fixed_samples_.empty() ? map_samples_ : fixed_samples_;
  if (samples.empty()) return o_.default_step_m;
  return std::accumulate(samples.begin(), samples.end(), 0.0) / static_cast<double>(samples.size());
}

}  // namespace camnav
