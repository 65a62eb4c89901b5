// Velocity profiles: property tests over random moves and limits (fixed seed), closed-form
// durations, stretching, synchronisation and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "klimt/profiles.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

using ProfileTest = test::Fixture;

constexpr double kTol = 1e-9;  // limits, relative
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

const char* name(ProfileKind k) {
  return k == ProfileKind::Trapezoidal ? "Trapezoidal" : k == ProfileKind::DoubleS ? "DoubleS" : "Quintic";
}

struct Case {
  ProfileKind kind;
  double p0, p1;
  AxisLimits lim;
};

std::string describe(const Case& c) {
  std::ostringstream os;
  os.precision(17);
  os << name(c.kind) << " p0=" << c.p0 << " p1=" << c.p1 << " v=" << c.lim.velocity << " a=" << c.lim.acceleration
     << " j=" << c.lim.jerk;
  return os.str();
}

#define PCHECK(cond, what)                                                     \
  do {                                                                         \
    if (!(cond)) {                                                             \
      std::ostringstream os_;                                                  \
      os_.precision(17);                                                       \
      os_ << describe(c) << " T=" << P.duration() << ": " #cond ": " << what; \
      return os_.str();                                                        \
    }                                                                          \
  } while (0)

double log_uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(rng));
}

Case random_case(std::mt19937_64& rng, ProfileKind kind) {
  std::uniform_real_distribution<double> u(0, 1);
  Case c{kind, 20 * u(rng) - 10, 0, {}};
  const double d = u(rng) < 0.03 ? 0.0 : log_uniform(rng, 1e-3, 30);
  c.p1 = c.p0 + (u(rng) < 0.5 ? -d : d);
  c.lim = {log_uniform(rng, 0.05, 5), log_uniform(rng, 0.1, 20), log_uniform(rng, 0.5, 500)};
  return c;
}

AxisState rest(double p) { return {p, 0, 0, 0}; }
bool same(const AxisState& x, const AxisState& y) { return x.p == y.p && x.v == y.v && x.a == y.a && x.j == y.j; }

// Every property of a rest-to-rest profile within c.lim, whatever its duration. Empty if all hold.
std::string check_profile(const Profile& P, const Case& c) {
  const double T = P.duration(), d = std::abs(c.p1 - c.p0);
  const double lo = std::min(c.p0, c.p1), hi = std::max(c.p0, c.p1), sg = c.p1 >= c.p0 ? 1 : -1;
  const double mag = std::max(std::abs(c.p0), std::abs(c.p1)) + d;
  const double ptol = kTol * d + 8 * kEps * mag;
  const double vmax = c.lim.velocity, amax = c.lim.acceleration, jmax = c.lim.jerk;
  const bool dbl = c.kind == ProfileKind::DoubleS, quintic = c.kind == ProfileKind::Quintic;
  const double vtol = kTol * vmax, atol = kTol * amax, jtol = kTol * jmax;

  PCHECK(P.kind() == c.kind && P.start() == c.p0 && P.end() == c.p1, "");
  PCHECK(std::isfinite(T) && T >= 0, "");
  PCHECK(T >= P.minimum_duration(), P.minimum_duration());
  // Exact end points, rest outside [0, T].
  PCHECK(same(P.sample(0), rest(c.p0)), P.sample(0).p << " " << P.sample(0).v << " " << P.sample(0).a);
  PCHECK(same(P.sample(T), rest(c.p1)), P.sample(T).p << " " << P.sample(T).v << " " << P.sample(T).a);
  PCHECK(same(P.sample(-1), rest(c.p0)), "");
  PCHECK(same(P.sample(T + 1), rest(c.p1)), "");
  PCHECK(same(P.sample(kNaN), rest(c.p0)), "");
  if (d == 0) {
    PCHECK(P.peak_velocity() == 0 && P.peak_acceleration() == 0, "");
    for (int k = 0; k <= 10; ++k) PCHECK(same(P.sample(T * k / 10), rest(c.p0)), k);
    return {};
  }
  PCHECK(T > 0, "");
  const int n = P.phases();
  PCHECK(n == (dbl ? 7 : quintic ? 1 : 3), n);
  PCHECK(P.phase_time(0) == 0 && P.phase_time(n) == T, P.phase_time(n));
  for (int i = 1; i <= n; ++i) PCHECK(P.phase_time(i) >= P.phase_time(i - 1), i);

  // Peak jerk (for the continuity and derivative tolerances): the limit, or the quintic's 60 d / T^3.
  const double jpk = dbl ? jmax : quintic ? 60 * d / (T * T * T) : 0;
  const double e = 1e-9 * T;

  std::vector<double> times;
  const int dense = 400;
  for (int k = 0; k <= dense; ++k) times.push_back(T * k / dense);
  for (int i = 0; i <= n; ++i) {
    const double tb = P.phase_time(i);
    for (double t : {tb - e, tb, tb + e}) times.push_back(std::clamp(t, 0.0, T));
  }
  if (quintic) {
    for (double s : {0.5, 0.5 - std::sqrt(3.0) / 6, 0.5 + std::sqrt(3.0) / 6}) times.push_back(s * T);
  }
  double maxv = 0, maxa = 0, maxj = 0;
  for (double t : times) {
    const AxisState s = P.sample(t);
    PCHECK(s.p >= lo - ptol && s.p <= hi + ptol, "t=" << t << " p=" << s.p);
    PCHECK(std::abs(s.v) <= vmax + vtol, "t=" << t << " v=" << s.v);
    PCHECK(sg * s.v >= -vtol, "t=" << t << " v=" << s.v << " (moves backwards)");
    PCHECK(std::abs(s.a) <= amax + atol, "t=" << t << " a=" << s.a);
    if (dbl) PCHECK(std::abs(s.j) <= jmax + jtol, "t=" << t << " j=" << s.j);
    if (c.kind == ProfileKind::Trapezoidal) PCHECK(s.j == 0, "t=" << t << " j=" << s.j);
    maxv = std::max(maxv, std::abs(s.v));
    maxa = std::max(maxa, std::abs(s.a));
    maxj = std::max(maxj, std::abs(s.j));
  }
  // The peaks reported are the peaks reached (they are at the sampled phase boundaries / points).
  PCHECK(std::abs(maxv - P.peak_velocity()) <= 1e-9 * P.peak_velocity(), maxv << " vs " << P.peak_velocity());
  PCHECK(std::abs(maxa - P.peak_acceleration()) <= 1e-9 * P.peak_acceleration(),
         maxa << " vs " << P.peak_acceleration());
  if (dbl) PCHECK(std::abs(maxj - jmax) <= 1e-12 * jmax, maxj);

  // Continuity at the ends (with the rest states) and at every phase boundary: position and
  // velocity always, acceleration for DoubleS and Quintic.
  for (int i = 0; i <= n; ++i) {
    const double tb = P.phase_time(i);
    const AxisState x = P.sample(tb - e), y = P.sample(tb + e);
    PCHECK(std::abs(x.p - y.p) <= 2 * e * vmax + ptol, "boundary " << i << ": p " << x.p << " | " << y.p);
    PCHECK(std::abs(x.v - y.v) <= 2 * e * amax + vtol, "boundary " << i << ": v " << x.v << " | " << y.v);
    if (c.kind != ProfileKind::Trapezoidal) {
      PCHECK(std::abs(x.a - y.a) <= 2 * e * jpk + atol, "boundary " << i << ": a " << x.a << " | " << y.a);
    }
  }
  // Numerical derivatives: central differences of p against v, and of v against a. The error is
  // at most L h / 2 for an L-Lipschitz derivative, plus rounding.
  const double h = 1e-5 * T;
  for (int k = 1; k < dense; ++k) {
    const double t = T * k / dense;
    if (t - h <= 0 || t + h >= T) continue;
    const AxisState m = P.sample(t - h), s = P.sample(t), q = P.sample(t + h);
    const double dp = (q.p - m.p) / (2 * h), dv = (q.v - m.v) / (2 * h);
    PCHECK(std::abs(dp - s.v) <= amax * h / 2 * (1 + 1e-6) + 8 * kEps * mag / h + vtol,
           "t=" << t << " dp/dt=" << dp << " v=" << s.v);
    bool straddles = false;  // the trapezoid's acceleration jumps at its phase boundaries
    for (int i = 1; i < n; ++i) straddles |= std::abs(t - P.phase_time(i)) <= h;
    if (c.kind == ProfileKind::Trapezoidal && straddles) continue;
    PCHECK(std::abs(dv - s.a) <= jpk * h / 2 * (1 + 1e-6) + 8 * kEps * (vmax + amax * T) / h + atol,
           "t=" << t << " dv/dt=" << dv << " a=" << s.a);
    // And of a against j: the double S' jerk is constant within a phase, the quintic's
    // derivative of jerk is at most 360 d / T^4.
    if (dbl && straddles) continue;
    const double da = (q.a - m.a) / (2 * h), snap = quintic ? 360 * d / (T * T * T * T) : 0;
    PCHECK(std::abs(da - s.j) <= snap * h / 2 * (1 + 1e-6) + 8 * kEps * (amax + jpk * T) / h + jtol * dbl,
           "t=" << t << " da/dt=" << da << " j=" << s.j);
  }
  return {};
}

// The fastest double S duration, found independently of the library's case analysis: the
// acceleration phase up to a peak velocity vp lasts ta(vp) (kinematics of a ramp-limited
// acceleration); the move must fit, vp ta(vp) <= h; the duration h/vp + ta(vp) decreases in vp.
double double_s_reference(double h, double v, double a, double j) {
  auto ta = [&](double vp) { return vp >= a * a / j ? a / j + vp / a : 2 * std::sqrt(vp / j); };
  double vp = v;
  if (v * ta(v) > h) {
    double lo = 0, hi = v;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (mid * ta(mid) <= h ? lo : hi) = mid;
    }
    vp = lo;
  }
  return h / vp + ta(vp);
}

double trapezoidal_reference(double d, double v, double a) {
  return d >= v * v / a ? d / v + v / a : 2 * std::sqrt(d / a);
}

double quintic_reference(double d, double v, double a) {
  return std::max(15 * d / (8 * v), std::sqrt(10 * d / (std::sqrt(3.0) * a)));
}

constexpr int kCases = 3000;

void random_profiles(ProfileKind kind) {
  std::mt19937_64 rng(20240611 + static_cast<int>(kind));
  int failures = 0;
  int v_reached = 0, a_reached = 0, both = 0, neither = 0, stretched = 0;
  for (int n = 0; n < kCases && failures < 5; ++n) {
    const Case c = random_case(rng, kind);
    const Profile P(kind, c.p0, c.p1, c.lim);
    const double d = std::abs(c.p1 - c.p0), vmax = c.lim.velocity, amax = c.lim.acceleration;
    std::string err = check_profile(P, c);
    // Minimal duration.
    if (err.empty() && d > 0) {
      const double T = P.duration();
      const bool vr = std::abs(P.peak_velocity() - vmax) <= 1e-9 * vmax;
      const bool ar = std::abs(P.peak_acceleration() - amax) <= 1e-9 * amax;
      double ref = 0;
      if (kind == ProfileKind::Trapezoidal) {
        ref = trapezoidal_reference(d, vmax, amax);
        if (!ar) err = describe(c) + ": trapezoid below its acceleration limit";
      } else if (kind == ProfileKind::DoubleS) {
        ref = double_s_reference(d, vmax, amax, c.lim.jerk);
        const bool jerk_only = std::abs(T - 4 * std::cbrt(d / (2 * c.lim.jerk))) <= 1e-12 * T;
        if (!vr && !ar && !jerk_only) err = describe(c) + ": no limit active";
      } else {
        ref = quintic_reference(d, vmax, amax);
        if (!vr && !ar) err = describe(c) + ": no limit active";
      }
      if (err.empty() && std::abs(T - ref) > 1e-9 * ref) {
        std::ostringstream os;
        os.precision(17);
        os << describe(c) << ": duration " << T << ", expected " << ref;
        err = os.str();
      }
      if (kind == ProfileKind::Trapezoidal && std::abs(T - ref) > 1e-12 * ref) err = describe(c) + ": not the closed form";
      v_reached += vr && !ar;
      a_reached += ar && !vr;
      both += vr && ar;
      neither += !vr && !ar;
    }
    // Stretched: exactly the duration asked, still within the limits, lower peak velocity.
    if (err.empty()) {
      std::uniform_real_distribution<double> u(0, 1);
      const double r = u(rng);
      const double factor = r < 0.05 ? 1 : r < 0.1 ? 1 + 1e-9 : r < 0.15 ? 1e3 : 1 + log_uniform(rng, 1e-6, 10);
      const double T2 = P.duration() * factor;
      Profile S = P;
      S.stretch_to(T2);
      ++stretched;
      if (S.duration() != T2) {
        err = describe(c) + ": stretched duration " + format_number(S.duration()) + " != " + format_number(T2);
      }
      if (err.empty()) err = check_profile(S, c);
      if (err.empty() && d > 0) {
        if (S.peak_velocity() > P.peak_velocity() * (1 + 1e-15)) err = describe(c) + ": stretched peak velocity higher";
        if (factor >= 1 + 1e-6 && !(S.peak_velocity() < P.peak_velocity())) {
          err = describe(c) + ": stretched peak velocity not lower";
        }
        if (factor == 1 && !same(S.sample(0.3 * T2), P.sample(0.3 * T2))) err = describe(c) + ": stretch to own duration changed it";
        // Stretch back to the minimum: the fastest profile again.
        S.stretch_to(S.minimum_duration());
        for (int k = 0; k <= 20 && err.empty(); ++k) {
          const double t = P.duration() * k / 20;
          if (!same(S.sample(t), P.sample(t))) err = describe(c) + ": stretch back to the minimum differs";
        }
      }
    }
    if (!err.empty()) {
      ADD_FAILURE() << err;
      ++failures;
    }
  }
  EXPECT_EQ(stretched, kCases);
  // The random limits cover every case of each kind.
  if (kind == ProfileKind::DoubleS) {
    EXPECT_GT(v_reached, kCases / 50) << "v reached, a not";
    EXPECT_GT(a_reached, kCases / 50) << "a reached, v not";
    EXPECT_GT(both, kCases / 50) << "both reached";
    EXPECT_GT(neither, kCases / 50) << "jerk only";
  } else if (kind == ProfileKind::Trapezoidal) {
    EXPECT_GT(both, kCases / 20) << "cruising";
    EXPECT_GT(a_reached, kCases / 20) << "triangular";
  } else {
    EXPECT_GT(v_reached, kCases / 20) << "velocity-limited";
    EXPECT_GT(a_reached, kCases / 20) << "acceleration-limited";
  }
}

TEST_F(ProfileTest, RandomTrapezoidal) { random_profiles(ProfileKind::Trapezoidal); }
TEST_F(ProfileTest, RandomDoubleS) { random_profiles(ProfileKind::DoubleS); }
TEST_F(ProfileTest, RandomQuintic) { random_profiles(ProfileKind::Quintic); }

// Moves on and just beside the boundaries between the cases (where a wrong threshold would
// overshoot a limit by a little), with random limits.
TEST_F(ProfileTest, CaseBoundaries) {
  std::mt19937_64 rng(5);
  int failures = 0;
  for (int n = 0; n < 300 && failures < 5; ++n) {
    const double v = log_uniform(rng, 0.05, 5), a = log_uniform(rng, 0.1, 20), j0 = log_uniform(rng, 0.5, 500);
    for (double f : {1 - 1e-3, 1 - 1e-6, 1 - 1e-12, 1.0, 1 + 1e-12, 1 + 1e-6, 1 + 1e-3}) {
      std::vector<Case> cases;
      auto add = [&](ProfileKind k, double h, AxisLimits lim) { cases.push_back({k, 0.5, 0.5 + h, lim}); };
      add(ProfileKind::Trapezoidal, f * v * v / a, {v, a, j0});
      add(ProfileKind::Quintic, f * (8 * v / 15) * (8 * v / 15) * 10 / (std::sqrt(3.0) * a), {v, a, j0});
      add(ProfileKind::DoubleS, f * 2 * a * a * a / (j0 * j0), {1e3 * v, a, j0});  // a reached or jerk only
      const double tj = std::min(a / j0, std::sqrt(v / j0)), ta = v * j0 >= a * a ? tj + v / a : 2 * tj;
      add(ProfileKind::DoubleS, f * v * ta, {v, a, j0});  // v reached or not
      const double j = f * a * a / v;                    // v j = a^2: a reached with v or not
      add(ProfileKind::DoubleS, 2 * v * (a / j + v / a), {v, a, j});
      add(ProfileKind::DoubleS, 0.5 * v * (a / j + v / a), {v, a, j});
      for (const Case& c : cases) {
        const Profile P(c.kind, c.p0, c.p1, c.lim);
        std::string err = check_profile(P, c);
        const double d = c.p1 - c.p0;
        const double ref = c.kind == ProfileKind::Trapezoidal ? trapezoidal_reference(d, c.lim.velocity, c.lim.acceleration)
                           : c.kind == ProfileKind::Quintic
                               ? quintic_reference(d, c.lim.velocity, c.lim.acceleration)
                               : double_s_reference(d, c.lim.velocity, c.lim.acceleration, c.lim.jerk);
        if (err.empty() && std::abs(P.duration() - ref) > 1e-9 * ref) err = describe(c) + ": not the fastest";
        Profile S = P;
        S.stretch_to(P.duration() * (1 + 1e-3));
        if (err.empty()) err = check_profile(S, c);
        if (!err.empty()) {
          ADD_FAILURE() << "f=" << f << ": " << err;
          ++failures;
        }
      }
    }
  }
}

TEST_F(ProfileTest, ClosedFormDurations) {
  const AxisLimits one{1, 1, 1};
  EXPECT_DOUBLE_EQ(Profile(ProfileKind::Trapezoidal, 0, 1, one).duration(), 2);  // exactly on the triangle
  EXPECT_DOUBLE_EQ(Profile(ProfileKind::Trapezoidal, 0, 4, one).duration(), 5);  // 4/1 + 1/1
  EXPECT_DOUBLE_EQ(Profile(ProfileKind::Trapezoidal, 0, 0.25, one).duration(), 1);  // 2 sqrt(0.25)
  // Double S, one case each: v and a reached (Tj = 1, Ta = 2, Tv = 8)...
  EXPECT_NEAR(Profile(ProfileKind::DoubleS, 0, 10, {1, 1, 1}).duration(), 12, 1e-14);
  // ...a reached, v not (Tj = 1, Ta = (1 + sqrt(41)) / 2)...
  EXPECT_NEAR(Profile(ProfileKind::DoubleS, 0, 10, {10, 1, 1}).duration(), 1 + std::sqrt(41.0), 1e-14);
  // ...v reached, a not (Tj = sqrt(v/j) = 1, Ta = 2, Tv = 10 - 2)...
  EXPECT_NEAR(Profile(ProfileKind::DoubleS, 0, 10, {1, 10, 1}).duration(), 12, 1e-14);
  // ...jerk only (Tj = cbrt(h / 2j) = 1).
  EXPECT_NEAR(Profile(ProfileKind::DoubleS, 0, 2, {10, 10, 1}).duration(), 4, 1e-14);
  // On the case boundaries: h = v Ta(v) with v j = a^2 (Tv = 0, Ta = 2 Tj = 2).
  EXPECT_NEAR(Profile(ProfileKind::DoubleS, 0, 2, {1, 1, 1}).duration(), 4, 1e-14);
  // Quintic: velocity-limited 15/8 d/v, acceleration-limited sqrt(10 d / (sqrt(3) a)).
  EXPECT_DOUBLE_EQ(Profile(ProfileKind::Quintic, 0, 8, {1, 100, 1}).duration(), 15);
  EXPECT_DOUBLE_EQ(Profile(ProfileKind::Quintic, 0, std::sqrt(3.0), {100, 10, 1}).duration(), 1);
  for (const Case& c : {Case{ProfileKind::Trapezoidal, 0, 1, one}, Case{ProfileKind::DoubleS, 0, 2, one},
                        Case{ProfileKind::DoubleS, 3, 1, {1, 1, 1}}, Case{ProfileKind::DoubleS, 0, 2, {10, 10, 1}},
                        Case{ProfileKind::Quintic, 0, 8, {1, 100, 1}}}) {
    EXPECT_EQ(check_profile(Profile(c.kind, c.p0, c.p1, c.lim), c), "");
  }
}

// The quintic's peak constants, found numerically: max v = 15/8 d/T at s = 1/2, max a = 10/sqrt(3)
// d/T^2 (= 5.7735 d/T^2).
TEST_F(ProfileTest, QuinticPeakConstants) {
  Profile P(ProfileKind::Quintic, 0, 1, {100, 100, 1});
  P.stretch_to(1);
  auto golden_max = [&](auto f, double lo, double hi) {
    const double g = (std::sqrt(5.0) - 1) / 2;
    for (int i = 0; i < 200; ++i) {
      const double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
      (f(x1) < f(x2) ? lo : hi) = f(x1) < f(x2) ? x1 : x2;
    }
    return f(0.5 * (lo + hi));
  };
  const double vmax = golden_max([&](double t) { return P.sample(t).v; }, 0, 1);
  const double amax = golden_max([&](double t) { return P.sample(t).a; }, 0, 0.5);
  EXPECT_NEAR(vmax, 15.0 / 8, 1e-12);
  EXPECT_NEAR(amax, 10 / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(amax, 5.7735, 1e-4);
  EXPECT_NEAR(P.peak_velocity(), 15.0 / 8, 1e-15);
  EXPECT_NEAR(P.peak_acceleration(), 10 / std::sqrt(3.0), 1e-14);
  EXPECT_EQ(P.sample(0.5).p, 0.5);
}

TEST_F(ProfileTest, NegativeDirectionMirrors) {
  for (ProfileKind k : {ProfileKind::Trapezoidal, ProfileKind::DoubleS, ProfileKind::Quintic}) {
    for (double d : {0.01, 0.7, 3.0, 40.0}) {
      const AxisLimits lim{1.5, 2, 7};
      const Profile up(k, 0, d, lim), down(k, 0, -d, lim);
      ASSERT_EQ(up.duration(), down.duration()) << name(k);
      for (int i = 0; i <= 50; ++i) {
        const double t = up.duration() * i / 50;
        const AxisState a = up.sample(t), b = down.sample(t);
        EXPECT_EQ(a.p, -b.p) << name(k) << " t=" << t;
        EXPECT_EQ(a.v, -b.v) << name(k) << " t=" << t;
        EXPECT_EQ(a.a, -b.a) << name(k) << " t=" << t;
        EXPECT_EQ(a.j, -b.j) << name(k) << " t=" << t;
      }
    }
  }
}

TEST_F(ProfileTest, ZeroDistance) {
  for (ProfileKind k : {ProfileKind::Trapezoidal, ProfileKind::DoubleS, ProfileKind::Quintic}) {
    Profile P(k, 1.25, 1.25, {1, 1, 1});
    EXPECT_EQ(P.duration(), 0) << name(k);
    EXPECT_EQ(P.peak_velocity(), 0);
    EXPECT_TRUE(same(P.sample(0), rest(1.25)));
    EXPECT_TRUE(same(P.sample(3), rest(1.25)));
    P.stretch_to(2);
    EXPECT_EQ(P.duration(), 2);
    for (double t : {-1.0, 0.0, 0.5, 1.0, 1.999, 2.0, 5.0}) EXPECT_TRUE(same(P.sample(t), rest(1.25))) << t;
    EXPECT_TRUE(same(Profile().sample(1), rest(0)));  // default: at rest at 0
  }
}

TEST_F(ProfileTest, StretchedNotTruncated) {
  for (ProfileKind k : {ProfileKind::Trapezoidal, ProfileKind::DoubleS, ProfileKind::Quintic}) {
    Profile P(k, -1, 2, {1, 2, 5});
    const double T = 3 * P.duration();
    P.stretch_to(T);
    EXPECT_EQ(P.duration(), T);
    EXPECT_LT(P.sample(0.9 * T).p, 2) << name(k);
    EXPECT_GT(P.sample(0.9 * T).v, 0) << name(k);
    EXPECT_EQ(P.sample(T).p, 2);
    EXPECT_EQ(check_profile(P, Case{k, -1, 2, {1, 2, 5}}), "");
  }
}

TEST_F(ProfileTest, StretchBelowMinimumThrows) {
  for (ProfileKind k : {ProfileKind::Trapezoidal, ProfileKind::DoubleS, ProfileKind::Quintic}) {
    Profile P(k, 0, 1, {1, 1, 1});
    const double T = P.duration();
    test::expect_error([&] { P.stretch_to(0.5 * T); }, {"stretch", format_number(0.5 * T), format_number(T)});
    test::expect_error([&] { P.stretch_to(kNaN); }, {"stretch", "nan"});
    test::expect_error([&] { P.stretch_to(kInf); }, {"stretch", "inf"});
    P.stretch_to(2 * T);
    P.stretch_to(1.5 * T);  // shorter than now but not than the minimum: fine
    EXPECT_EQ(P.duration(), 1.5 * T);
    EXPECT_EQ(P.minimum_duration(), T);
  }
}

TEST_F(ProfileTest, InvalidLimitsThrow) {
  for (ProfileKind k : {ProfileKind::Trapezoidal, ProfileKind::DoubleS, ProfileKind::Quintic}) {
    for (double bad : {0.0, -1.5, kNaN, kInf, -kInf}) {
      test::expect_error([&] { Profile(k, 0, 1, {bad, 1, 1}); }, {"velocity", format_number(bad)});
      test::expect_error([&] { Profile(k, 0, 1, {1, bad, 1}); }, {"acceleration", format_number(bad)});
      if (k == ProfileKind::DoubleS) {
        test::expect_error([&] { Profile(k, 0, 1, {1, 1, bad}); }, {"jerk", format_number(bad)});
      } else {
        EXPECT_NO_THROW(Profile(k, 0, 1, {1, 1, bad})) << "jerk is not used by " << name(k);
      }
      test::expect_error([&] { SyncProfile(k, {0, 0}, {1, 1}, {{1, 1, 1}, {1, bad, 1}}); },
                         {"axis 1", "acceleration", format_number(bad)});
    }
    test::expect_error([&] { Profile(k, kNaN, 1, {1, 1, 1}); }, {"position", "nan"});
    test::expect_error([&] { Profile(k, 0, kInf, {1, 1, 1}); }, {"position", "inf"});
    test::expect_error([&] { Profile(k, -1e308, 1e308, {1, 1, 1}); }, {"distance"});
    test::expect_error([&] { SyncProfile(k, {0, 0}, {1}, {{}, {}}); }, {"2 start", "1 end", "2 axis limits"});
  }
}

TEST_F(ProfileTest, SyncRandom) {
  std::mt19937_64 rng(77);
  std::vector<AxisState> out(7);
  for (ProfileKind k : {ProfileKind::Trapezoidal, ProfileKind::DoubleS, ProfileKind::Quintic}) {
    int failures = 0;
    for (int n = 0; n < 500 && failures < 5; ++n) {
      std::vector<Case> cases;
      std::vector<double> p0, p1;
      std::vector<AxisLimits> lim;
      for (int i = 0; i < 7; ++i) {
        cases.push_back(random_case(rng, k));
        p0.push_back(cases.back().p0);
        p1.push_back(cases.back().p1);
        lim.push_back(cases.back().lim);
      }
      const SyncProfile S(k, p0, p1, lim);
      ASSERT_EQ(S.axes(), 7);
      double T = 0;
      int slowest = 0;
      std::vector<Profile> alone;
      for (int i = 0; i < 7; ++i) {
        alone.emplace_back(k, p0[i], p1[i], lim[i]);
        if (alone[i].duration() > T) T = alone[i].duration(), slowest = i;
      }
      std::string err;
      if (S.duration() != T) err = "sync duration " + format_number(S.duration()) + " != " + format_number(T);
      for (int i = 0; i < 7 && err.empty(); ++i) {
        const Profile& P = S.axis(i);
        if (P.duration() != T) err = "axis " + std::to_string(i) + " ends at " + format_number(P.duration());
        if (err.empty()) err = check_profile(P, cases[i]);
        // Stretched, not truncated: the axis reaches p1 only at the end.
        const AxisState s = P.sample(0.9 * T);
        if (err.empty() && p0[i] != p1[i] && !(std::abs(s.p - p1[i]) > 0 && s.v * (p1[i] - p0[i]) > 0)) {
          err = describe(cases[i]) + ": already at the goal at 0.9 T";
        }
      }
      for (int k2 = 0; k2 <= 30 && err.empty(); ++k2) {
        const double t = T * k2 / 30;
        if (!same(S.axis(slowest).sample(t), alone[slowest].sample(t))) err = "slowest axis changed";
        S.sample(t, out.data());
        for (int i = 0; i < 7; ++i) {
          if (!same(out[i], S.axis(i).sample(t))) err = "SyncProfile::sample differs from axis " + std::to_string(i);
        }
      }
      if (err.empty()) {
        SyncProfile L = S;
        L.stretch_to(1.7 * T);
        for (int i = 0; i < 7 && err.empty(); ++i) {
          if (L.axis(i).duration() != 1.7 * T) err = "sync stretch: axis " + std::to_string(i);
          if (err.empty()) err = check_profile(L.axis(i), cases[i]);
        }
        if (L.duration() != 1.7 * T) err = "sync stretch duration";
        if (err.empty()) {
          try {
            L.stretch_to(0.99 * T);
            err = "sync stretch below the minimum did not throw";
          } catch (const Error&) {
          }
        }
      }
      if (!err.empty()) {
        ADD_FAILURE() << name(k) << " case " << n << ": " << err;
        ++failures;
      }
    }
  }
}

TEST_F(ProfileTest, SyncZeroAxesAndIdleAxes) {
  const SyncProfile none(ProfileKind::DoubleS, {}, {}, {});
  EXPECT_EQ(none.axes(), 0);
  EXPECT_EQ(none.duration(), 0);
  const SyncProfile S(ProfileKind::DoubleS, {0, 5, 1}, {2, 5, 1.5}, {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}});
  EXPECT_EQ(S.axis(1).duration(), S.duration());
  EXPECT_TRUE(same(S.axis(1).sample(0.5 * S.duration()), rest(5)));
  EXPECT_EQ(S.axis(0).duration(), S.axis(0).minimum_duration());  // the slowest axis is not stretched
  EXPECT_LT(S.axis(2).minimum_duration(), S.duration());
}

}  // namespace
}  // namespace klimt
