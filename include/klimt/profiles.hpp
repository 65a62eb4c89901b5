// Velocity profiles: one axis from rest to rest, and several axes synchronised.
//
// Every profile is exact and analytic: sample(t) gives position, velocity, acceleration and jerk
// at any time. Profiles are rest to rest (zero velocity and acceleration at both ends); motions
// are joined by blending (trajectory.hpp), not by non-zero boundary velocities.
#pragma once

#include <array>
#include <vector>

namespace klimt {

enum class ProfileKind {
  Trapezoidal,  ///< velocity and acceleration limited (bang-coast-bang in acceleration)
  DoubleS,      ///< velocity, acceleration and jerk limited (seven phases at most)
  Quintic,      ///< 5th-order polynomial, zero velocity and acceleration at both ends
};

/// Limits of one axis. Trapezoidal uses velocity and acceleration, DoubleS also jerk, Quintic
/// velocity and acceleration (its duration is the shortest that respects both).
struct AxisLimits {
  double velocity = 1, acceleration = 1, jerk = 10;
};

struct AxisState {
  double p = 0, v = 0, a = 0, j = 0;
};

/// A rest-to-rest profile of one axis from p0 to p1.
class Profile {
 public:
  Profile() = default;
  /// The fastest profile of `kind` within `limits` (all positive; throws klimt::Error otherwise).
  Profile(ProfileKind kind, double p0, double p1, const AxisLimits& limits);

  /// Re-plans the same move to last exactly `duration` (>= minimum_duration(), else throws
  /// klimt::Error), by lowering the peak velocity (and acceleration where needed), so that it is
  /// stretched, not truncated.
  void stretch_to(double duration);

  double duration() const { return duration_; }
  /// The duration of the fastest profile within the limits (duration() until stretched).
  double minimum_duration() const { return min_duration_; }
  double start() const { return p0_; }
  double end() const { return p1_; }
  ProfileKind kind() const { return kind_; }
  /// Peak velocity and acceleration actually reached (magnitudes).
  double peak_velocity() const;
  double peak_acceleration() const;

  /// State at time t (clamped to [0, duration]). No allocation. Inside (0, duration) it is the
  /// exact profile (jerk and, for Trapezoidal, acceleration are right-continuous at phase
  /// boundaries); at t <= 0 and t >= duration it is the rest state at p0 / p1 (v = a = j = 0).
  AxisState sample(double t) const;

  /// Phases of the piecewise profile (Trapezoidal 3, DoubleS 7, Quintic 1; zero-length phases
  /// included) and their start times, phase_time(0) = 0, phase_time(phases()) = duration().
  int phases() const { return phases_; }
  double phase_time(int i) const { return t_[i]; }

 private:
  void plan(double v, double a, double j);  ///< the fastest profile within v, a, j
  void build_rest(double duration);
  void build_trapezoidal(double ta, double vpeak, double duration);
  void build_double_s(double tj, double ta, double apeak, double duration);
  void build_quintic(double duration);
  ProfileKind kind_ = ProfileKind::Trapezoidal;
  double p0_ = 0, p1_ = 0, sign_ = 1, distance_ = 0;
  AxisLimits limits_;
  double duration_ = 0, min_duration_ = 0;
  double peak_v_ = 0, peak_a_ = 0;
  // Phase boundaries; t_[k] for k > phases_ equals the duration.
  std::array<double, 8> t_{};   ///< phase start times, t_[0] = 0, t_[phases] = duration
  /// State at each phase start, for exact evaluation; s_[i].j is the jerk throughout phase i
  /// (zero for Trapezoidal, whose s_[i].a is then the acceleration throughout phase i).
  std::array<AxisState, 8> s_{};
  int phases_ = 0;
  // Quintic: 1 / duration and the signed distance over duration^0..3.
  double inv_t_ = 0;
  std::array<double, 4> q_{};
};

/// Several axes moving together: each axis' fastest profile is found, the slowest sets the
/// duration, and every other axis is stretched to it so that all start and end together.
class SyncProfile {
 public:
  SyncProfile() = default;
  SyncProfile(ProfileKind kind, const std::vector<double>& p0, const std::vector<double>& p1,
              const std::vector<AxisLimits>& limits);
  /// Stretches all axes to `duration` (>= the slowest axis' minimum duration, which is duration()
  /// as constructed; throws klimt::Error otherwise, changing nothing).
  void stretch_to(double duration);
  double duration() const { return duration_; }
  int axes() const { return static_cast<int>(axis_.size()); }
  const Profile& axis(int i) const { return axis_[i]; }
  /// States of all axes at t into `out` (size axes()). No allocation.
  void sample(double t, AxisState* out) const;

 private:
  std::vector<Profile> axis_;
  double duration_ = 0;
};

}  // namespace klimt
