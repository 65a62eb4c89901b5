// Rest-to-rest velocity profiles (trapezoidal, double S, quintic) and their synchronisation.
//
// Every profile is stored as the state at the start of each phase plus the (constant) jerk in the
// phase, so that sample() is one cubic per call. The states are written in closed form, the second
// half of the move as the mirror image of the first (p(T - t) = p0 + p1 - p(t), v symmetric, a
// antisymmetric), so that the end state is exactly p1 and the profile is symmetric to rounding.
//
// Double S: L. Biagiotti and C. Melchiorri, "Trajectory Planning for Automatic Machines and
// Robots", Springer 2008, section 3.4 (trajectory with double S velocity profile), here only the
// rest-to-rest case v0 = v1 = 0, where the profile is symmetric (Ta = Td, Tj1 = Tj2 = Tj):
//   1. v_max reached (Tv >= 0): a_max reached when v_max * j_max >= a_max^2 (Tj = a/j,
//      Ta = Tj + v/a), otherwise not (Tj = sqrt(v/j), Ta = 2 Tj);
//   2. v_max not reached (Tv = 0): a_max reached when h >= 2 a^3 / j^2 (Tj = a/j,
//      Ta = (Tj + sqrt(Tj^2 + 4 h / a)) / 2), otherwise only jerk phases (Tj = cbrt(h / (2 j)),
//      Ta = 2 Tj).
// The code is written from these relations, not taken from the book.
#include "klimt/profiles.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "klimt/error.hpp"

namespace klimt {
namespace {

void check_limit(double value, const char* name) {
  if (!(value > 0) || !std::isfinite(value)) {
    throw Error(std::string("profile: ") + name + " limit must be positive and finite, got " +
                format_number(value));
  }
}

// Double S acceleration phase from rest up to velocity v with acceleration limit a and jerk j:
// jerk-phase length tj, whole acceleration phase ta (>= 2 tj) and the peak acceleration.
struct AccelPhase {
  double tj, ta, apeak;
};

inline AccelPhase accel_phase(double v, double a, double j) {
  const double tja = a / j;
  if (v >= a * tja) return {tja, tja + v / a, a};  // a reached: ramp, constant a, ramp
  const double tj = std::sqrt(v / j);
  return {tj, 2 * tj, j * tj};
}

}  // namespace

Profile::Profile(ProfileKind kind, double p0, double p1, const AxisLimits& limits)
    : kind_(kind), p0_(p0), p1_(p1), limits_(limits) {
  if (kind != ProfileKind::Trapezoidal && kind != ProfileKind::DoubleS && kind != ProfileKind::Quintic) {
    throw Error("profile: unknown profile kind " + std::to_string(static_cast<int>(kind)));
  }
  if (!std::isfinite(p0) || !std::isfinite(p1)) {
    throw Error("profile: start and end positions must be finite, got " + format_number(p0) + " and " +
                format_number(p1));
  }
  check_limit(limits.velocity, "velocity");
  check_limit(limits.acceleration, "acceleration");
  if (kind == ProfileKind::DoubleS) check_limit(limits.jerk, "jerk");
  distance_ = std::abs(p1 - p0);
  if (!std::isfinite(distance_)) {
    throw Error("profile: distance from " + format_number(p0) + " to " + format_number(p1) + " is not finite");
  }
  sign_ = p1 >= p0 ? 1.0 : -1.0;
  plan(limits.velocity, limits.acceleration, limits.jerk);
  min_duration_ = duration_;
}

void Profile::plan(double v, double a, double j) {
  const double h = distance_;
  if (h == 0) {
    build_rest(0);
    return;
  }
  switch (kind_) {
    case ProfileKind::Trapezoidal:
      if (h >= v * (v / a)) {
        build_trapezoidal(v / a, v, h / v + v / a);  // cruise at v
      } else {
        const double ta = std::sqrt(h / a);  // triangular
        build_trapezoidal(ta, a * ta, 2 * ta);
      }
      break;
    case ProfileKind::DoubleS: {
      AccelPhase ph = accel_phase(v, a, j);
      const double tv = h / v - ph.ta;
      if (tv >= 0) {
        build_double_s(ph.tj, ph.ta, ph.apeak, 2 * ph.ta + tv);  // case 1: v reached
        break;
      }
      const double tja = a / j;  // case 2: v not reached, Tv = 0
      if (h >= 2 * a * tja * tja) {
        ph = {tja, 0.5 * (tja + std::sqrt(tja * tja + 4 * h / a)), a};
      } else {
        const double tj = std::cbrt(h / (2 * j));
        ph = {tj, 2 * tj, j * tj};
      }
      build_double_s(ph.tj, ph.ta, ph.apeak, 2 * ph.ta);
      break;
    }
    case ProfileKind::Quintic:
      // Peak velocity 15 h / (8 T) at s = 1/2; peak acceleration 10 h / (sqrt(3) T^2) at
      // s = 1/2 -+ sqrt(3)/6, where s(1-s)(1-2s) = sqrt(3)/18 and a = 60 h s(1-s)(1-2s) / T^2.
      build_quintic(std::max(15 * h / (8 * v), std::sqrt(10 * h / (std::sqrt(3.0) * a))));
      break;
  }
}

void Profile::build_rest(double duration) {
  duration_ = duration;
  phases_ = 1;
  t_.fill(duration);
  t_[0] = 0;
  s_.fill(AxisState{p0_, 0, 0, 0});
  peak_v_ = peak_a_ = 0;
  inv_t_ = 0;
  q_.fill(0);
}

void Profile::build_trapezoidal(double ta, double vpeak, double duration) {
  const double a = sign_ * limits_.acceleration, v = sign_ * vpeak, dp = sign_ * (vpeak * ta / 2);
  duration_ = duration;
  phases_ = 3;
  t_.fill(duration);
  t_[0] = 0;
  t_[1] = std::min(ta, duration / 2);
  t_[2] = std::max(t_[1], duration - ta);
  s_[0] = {p0_, 0, a, 0};
  s_[1] = {p0_ + dp, v, 0, 0};
  s_[2] = {p1_ - dp, v, -a, 0};
  s_[3] = {p1_, 0, 0, 0};
  for (int i = 4; i < 8; ++i) s_[i] = s_[3];
  peak_v_ = vpeak;
  peak_a_ = limits_.acceleration;
}

void Profile::build_double_s(double tj, double ta, double apeak, double duration) {
  const double h = distance_, vpeak = apeak * (ta - tj);
  // First half (unsigned, relative to p0); the second half mirrors it.
  const double v1 = apeak * tj / 2, q1 = apeak * tj * tj / 6;
  const double v2 = vpeak - v1, q2 = vpeak * ta / 2 - v2 * tj - apeak * tj * tj / 3;
  const double q3 = vpeak * ta / 2;
  const double sg = sign_, j = sg * limits_.jerk, a = sg * apeak;
  duration_ = duration;
  phases_ = 7;
  t_ = {0, tj, ta - tj, ta, duration - ta, duration - ta + tj, duration - tj, duration};
  for (int i = 1; i < 8; ++i) t_[i] = std::clamp(t_[i], t_[i - 1], duration);  // rounding only
  s_[0] = {p0_, 0, 0, j};
  s_[1] = {p0_ + sg * q1, sg * v1, a, 0};
  s_[2] = {p0_ + sg * q2, sg * v2, a, -j};
  s_[3] = {p0_ + sg * q3, sg * vpeak, 0, 0};
  s_[4] = {p0_ + sg * (h - q3), sg * vpeak, 0, -j};
  s_[5] = {p0_ + sg * (h - q2), sg * v2, -a, 0};
  s_[6] = {p0_ + sg * (h - q1), sg * v1, -a, j};
  s_[7] = {p1_, 0, 0, 0};
  peak_v_ = vpeak;
  peak_a_ = apeak;
}

void Profile::build_quintic(double duration) {
  const double d = sign_ * distance_;
  duration_ = duration;
  phases_ = 1;
  t_.fill(duration);
  t_[0] = 0;
  s_.fill(AxisState{p0_, 0, 0, 0});
  s_[1] = {p1_, 0, 0, 0};
  inv_t_ = 1 / duration;
  q_ = {d, d * inv_t_, d * inv_t_ * inv_t_, d * inv_t_ * inv_t_ * inv_t_};
  peak_v_ = 15 * distance_ / (8 * duration);
  peak_a_ = 10 * distance_ / (std::sqrt(3.0) * duration * duration);
}

void Profile::stretch_to(double duration) {
  if (!std::isfinite(duration) || !(duration >= min_duration_)) {
    throw Error("profile: cannot stretch to duration " + format_number(duration) + ": the minimum is " +
                format_number(min_duration_));
  }
  if (duration == duration_) return;
  const double h = distance_, a = limits_.acceleration, vmax = limits_.velocity;
  if (h == 0) {
    build_rest(duration);
    return;
  }
  if (duration == min_duration_) {
    plan(limits_.velocity, limits_.acceleration, limits_.jerk);
    return;
  }
  const double T = duration;
  switch (kind_) {
    case ProfileKind::Trapezoidal: {
      // T = h/v + v/a  <=>  v^2 - a T v + a h = 0 (real roots iff T >= 2 sqrt(h/a), the
      // triangular minimum). The smaller root, v <= sqrt(a h), is on the decreasing branch of
      // T(v) and equals v_max at the cruising minimum; written without cancellation, and with
      // T^2 - 4 h/a = (T - 2r)(T + 2r), r = sqrt(h/a), so that a long T does not overflow.
      const double r = std::sqrt(h / a);
      const double disc = std::max(0.0, (T - 2 * r) * (T + 2 * r));
      const double v = std::min(vmax, 2 * h / (T + std::sqrt(disc)));
      build_trapezoidal(v / a, v, T);
      break;
    }
    case ProfileKind::DoubleS: {
      // With a and j kept, a peak velocity v below the fastest profile's gives
      // T(v) = h/v + Ta(v) (Tv >= 0), continuous and decreasing in v, -> infinity as v -> 0:
      //   v >= a^2/j:  T = h/v + v/a + a/j      (quadratic in v, closed form)
      //   v <  a^2/j:  T = h/v + 2 sqrt(v/j)     (w = sqrt(v): h/w^2 + 2w/sqrt(j), convex)
      const double j = limits_.jerk, tja = a / j, vc = a * tja;
      double v;
      if (vc <= vmax && h >= 2 * vc * tja && T <= h / vc + 2 * tja) {
        const double B = T - tja, r = std::sqrt(h / a);
        const double disc = std::max(0.0, (B - 2 * r) * (B + 2 * r));
        v = 2 * h / (B + std::sqrt(disc));
      } else {
        // Newton on g(w) = h/w^2 + 2w/k - T (k = sqrt(j)) from w0 = sqrt(h/T), where g(w0) > 0:
        // g is convex and decreasing up to the root, so the iterates rise monotonically to it
        // (w0 is within a factor sqrt(2) of the root: converges in a handful of steps). After a
        // step s the error is O(s^2 / w): a step below 1e-9 w leaves it at rounding level.
        const double k = std::sqrt(j);
        double w = std::sqrt(h / T);
        for (int it = 0; it < 60; ++it) {
          const double w2 = w * w;
          const double g = h / w2 + 2 * w / k - T, gp = -2 * h / (w2 * w) + 2 / k;
          const double step = g / gp;
          w -= step;
          if (!(std::abs(step) > 1e-9 * w)) break;
        }
        v = w * w;
      }
      const AccelPhase ph = accel_phase(std::min(v, vmax), a, j);
      build_double_s(ph.tj, ph.ta, ph.apeak, T);
      break;
    }
    case ProfileKind::Quintic:
      build_quintic(T);
      break;
  }
}

double Profile::peak_velocity() const { return peak_v_; }
double Profile::peak_acceleration() const { return peak_a_; }

AxisState Profile::sample(double t) const {
  if (!(t > 0)) return {p0_, 0, 0, 0};  // also NaN
  if (t >= duration_) return {p1_, 0, 0, 0};
  if (kind_ == ProfileKind::Quintic) {
    const double s = t * inv_t_, u = 1 - s;
    return {p0_ + q_[0] * (s * s * s * (10 + s * (6 * s - 15))), q_[1] * (30 * s * s * u * u),
            q_[2] * (60 * s * u * (1 - 2 * s)), q_[3] * (60 + s * (360 * s - 360))};
  }
  int i = 0;
  for (int k = 1; k < 8; ++k) i += t >= t_[k];  // t_[k > phases_] == duration_ > t
  const AxisState& s = s_[i];
  const double dt = t - t_[i];
  return {s.p + dt * (s.v + dt * (0.5 * s.a + dt * (s.j * (1.0 / 6)))), s.v + dt * (s.a + 0.5 * dt * s.j),
          s.a + dt * s.j, s.j};
}

SyncProfile::SyncProfile(ProfileKind kind, const std::vector<double>& p0, const std::vector<double>& p1,
                         const std::vector<AxisLimits>& limits) {
  if (p0.size() != p1.size() || p0.size() != limits.size()) {
    throw Error("sync profile: " + std::to_string(p0.size()) + " start positions, " + std::to_string(p1.size()) +
                " end positions and " + std::to_string(limits.size()) + " axis limits (must be equal)");
  }
  axis_.reserve(p0.size());
  for (size_t i = 0; i < p0.size(); ++i) {
    try {
      axis_.emplace_back(kind, p0[i], p1[i], limits[i]);
    } catch (const Error& e) {
      throw Error("sync profile: axis " + std::to_string(i) + ": " + e.what());
    }
    duration_ = std::max(duration_, axis_.back().duration());
  }
  for (Profile& a : axis_) {
    if (a.duration() != duration_) a.stretch_to(duration_);
  }
}

void SyncProfile::stretch_to(double duration) {
  double minimum = 0;
  for (const Profile& a : axis_) minimum = std::max(minimum, a.minimum_duration());
  if (!std::isfinite(duration) || !(duration >= minimum)) {
    throw Error("sync profile: cannot stretch to duration " + format_number(duration) + ": the minimum is " +
                format_number(minimum));
  }
  for (Profile& a : axis_) a.stretch_to(duration);
  duration_ = duration;
}

void SyncProfile::sample(double t, AxisState* out) const {
  for (size_t i = 0; i < axis_.size(); ++i) out[i] = axis_[i].sample(t);
}

}  // namespace klimt
