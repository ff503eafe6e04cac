// Dead reckoning by the phone's steps: its pedometer's count (a step detector's, any origin)
// times a step length the fixes measure, along the camera's heading on the floor, which the
// attitude gives once the fixes tie it to the floor (HeadingReference). It does not drift with
// what the images show: a passer-by walking along, a plain wall, a blurred turn. It drifts with
// the distance walked instead (a step's length varies, a step is missed or one counted that was
// not), which the fixes bound. The navigation session pulls the odometry's track towards it and
// carries the user on it where the odometry has lost them (SessionOptions).
#pragma once

#include <deque>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/geometry/rigid3.h"
#include "core/vo/heading_reference.h"

namespace camnav {

struct DeadReckoningOptions {
  // The step length: default_step_m (a grown-up's at a walking pace; off by default_step_share
  // of it, 1 sigma) until the fixes measure it, as the straight distance between
  // two frames a fix placed on which a step was counted, at least calibration_m and
  // calibration_min_steps apart and at most calibration_window_s, their cameras' headings within
  // calibration_max_turn_deg (a straight walk: a chord across a turn is short), over the steps
  // counted between; the mean of the last calibration_samples such, each within
  // [min_step_m, max_step_m].
  double default_step_m = 0.7;
  double default_step_share = 0.15;
  double calibration_m = 2.0;
  double calibration_min_steps = 3.0;
  double calibration_window_s = 5.0;
  double calibration_max_turn_deg = 15.0;
  int calibration_samples = 50;
  double min_step_m = 0.3;
  double max_step_m = 1.2;
  // Between two counts the distance walked grows at the cadence of the last cadence_steps
  // steps, when at least min_cadence_steps of them came each within max_step_gap_s of the
  // last (a lone step, as one a pedometer counts while the user stands, is no cadence): at
  // most one step ahead of the count, and back at the count once overdue_steps steps of that
  // cadence have passed with none counted (a user who stops).
  int cadence_steps = 3;
  double min_cadence_steps = 2.0;
  double max_step_gap_s = 1.5;
  double overdue_steps = 1.5;
  // A count that goes back or jumps by more than a step and max_steps_per_s x the time since
  // the last (a pedometer that restarted) starts the count again from it, with no distance
  // walked.
  double max_steps_per_s = 5.0;
  // How far the dead-reckoned position is off (1 sigma): this share of the distance walked
  // since the last fix once the fixes measured the step length (default_step_share before),
  // and the heading's uncertainty across it.
  double step_error_share = 0.05;
  // Beside that, the count is a share of a step behind or ahead of the steps walked (the first
  // step after standing is counted once it is walked): count_phase_share of a step.
  double count_phase_share = 0.5;
  HeadingReferenceOptions heading;

  std::optional<std::string> Check() const;
};

class DeadReckoning {
 public:
  explicit DeadReckoning(DeadReckoningOptions options = {});

  // One frame's readings: the pedometer's count and the phone's attitude (ref_from_cam), each
  // when the phone sends it. Moves the dead-reckoned position by the steps since the last frame.
  void Advance(double t_s, const std::optional<double>& steps,
               const std::optional<Eigen::Quaterniond>& ref_from_cam);
  // The frame was placed by a fix (the track's pose once fused with it): the dead-reckoned
  // position starts again there, and the heading reference and the step length learn from it.
  void Anchor(double t_s, const Rigid3d& cam_from_floor,
              const std::optional<Eigen::Quaterniond>& ref_from_cam);
  // A frame placed in metres without a fix (the odometry tracking a map the fixes scaled): the
  // step length learns from it as from a fixed frame; the position is left as it is.
  void Measure(double t_s, const Rigid3d& cam_from_floor);
  // Forgets the position (another floor, a map started elsewhere); keeps what it learnt.
  void Unanchor() { position_.reset(); }

  // The camera's centre on the floor (x, y) by the steps since the last fix: when anchored and
  // the attitude's heading is known.
  std::optional<Eigen::Vector2d> Position() const;
  // Its uncertainty (1 sigma, metres).
  double SigmaM() const;
  // The uncertainty (1 sigma, metres) of the way the steps carried the user since they had
  // carried `carried_m` (as carried_m()): SigmaM's over that part of the walk alone.
  double SigmaSinceM(double carried_m) const;
  // Walked by the steps since the anchor (metres).
  double carried_m() const { return carried_m_; }
  // The camera's rotation on the floor from an attitude reading, once the fixes tie it.
  std::optional<Eigen::Matrix3d> FloorFromCam(double t_s,
                                              const Eigen::Quaterniond& ref_from_cam) const;
  double step_length_m() const;
  // Measured, by the fixes or the odometry; the fixes' length once they measured it (the
  // odometry's till then).
  bool step_length_measured() const { return !fixed_samples_.empty() || !map_samples_.empty(); }
  // Measured between fixed frames (Anchor), not only the odometry's (Measure).
  bool step_length_fixed() const { return !fixed_samples_.empty(); }

 private:
  // The steps counted by t_s, grown at the cadence since the last count (DeadReckoningOptions).
  std::optional<double> StepsAt(double t_s) const;
  // A frame placed in metres (a fix's, or the odometry's): a step length sample against the
  // oldest such frame of the calibration window (DeadReckoningOptions::calibration_*).
  void LearnStepLength(double t_s, const Rigid3d& cam_from_floor, bool fixed);

  DeadReckoningOptions o_;
  HeadingReference heading_;
  // The counts seen: (when a count changed, the count), the last few.
  std::deque<std::pair<double, double>> counts_;
  std::optional<double> last_steps_;   // the walked steps (StepsAt) at the last frame
  std::optional<double> last_step_t_;  // when the count last went up
  double first_count_t_ = 0.0;         // when the first count (not a step) came
  std::optional<Eigen::Vector2d> position_;
  double carried_m_ = 0.0;
  double heading_sigma_rad_ = 0.0;  // the attitude's heading's uncertainty at the last frame
  // The frames placed in metres of the last calibration_window_s: time, centre, heading, steps.
  struct Placed {
    double t_s;
    Eigen::Vector2d centre;
    double heading_deg;
    double steps;
    bool fixed;  // a fix's (else the odometry's)
  };
  std::deque<Placed> placed_;
  std::deque<double> fixed_samples_;  // step lengths between fixed frames
  std::deque<double> map_samples_;    // between frames the odometry placed (or one and a fix)
};

}  // namespace camnav
