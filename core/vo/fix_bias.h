// Whether the fixes fused into a track keep pulling it the same way. Each agreeing fix is
// fused with the track by a Kalman update that weighs it against the track's uncertainty; that
// uncertainty assumes the track's error grows slowly and at random between fixes. A track that
// is wrong in a steady way (the map follows a passer-by walking ahead, its steps too short)
// keeps a steady offset from a run of fixes that are each within their own uncertainty of it,
// and the update, trusting the track, closes only part of it each time. Over a window of recent
// fixes the innovations (fix minus track) then add up beyond their spread: the sum's chi-square
// (two degrees of freedom, on the floor's plane) over the sum of their variances exceeds
// `chi2`. Their mean is the track's bias, which the tracker adds to the track's covariance so
// that the next update takes more of the fix.
#pragma once

#include <deque>
#include <optional>
#include <string>

#include <Eigen/Core>

namespace camnav {

struct FixBiasOptions {
  // The fixes looked at: those of the last window_s seconds (0: the test is off).
  double window_s = 2.0;
  // At least this many of them.
  int min_fixes = 3;
  // Chi-square with 2 degrees of freedom: 13.8 is exceeded by chance once in 1000 windows.
  double chi2 = 13.8;

  std::optional<std::string> Check() const;
};

class FixBias {
 public:
  explicit FixBias(FixBiasOptions options = {}) : o_(options) {}

  // One agreeing fix at `t_s`: `innovation_m` is the fix's position minus the track's on the
  // floor's plane, `variance_m2` the variance per axis of the two together (the track's and the
  // fix's). The track's bias on the floor's plane, when the window shows one.
  std::optional<Eigen::Vector2d> Add(double t_s, const Eigen::Vector2d& innovation_m,
                                     double variance_m2);
  void Clear() { window_.clear(); }

 private:
  struct Innovation {
    double t_s;
    Eigen::Vector2d d_m;
    double variance_m2;
  };
  FixBiasOptions o_;
  std::deque<Innovation> window_;
};

}  // namespace camnav
