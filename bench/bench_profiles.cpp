// Velocity profiles: synchronised 7-axis plans (trapezoidal, double S, quintic) and sampling.
#include <benchmark/benchmark.h>

#include <vector>

#include "klimt/profiles.hpp"

namespace {

using klimt::AxisLimits;
using klimt::AxisState;
using klimt::Profile;
using klimt::ProfileKind;
using klimt::SyncProfile;

struct Move {
  std::vector<double> p0, p1;
  std::vector<AxisLimits> limits;
};

// A 7-DoF arm (Franka-like velocity and acceleration limits, moderate jerk limits, so that the
// axes fall into different double S cases: some reach v, some a, some only j).
Move arm_move() {
  Move m;
  m.p0 = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};
  m.p1 = {1.2, 0.3, -0.05, -1.1, 0.9, 2.4, -0.5};
  const double v[] = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  const double a[] = {15, 7.5, 10, 12.5, 15, 20, 20};
  const double j[] = {75, 37.5, 50, 62.5, 75, 100, 100};
  for (int i = 0; i < 7; ++i) m.limits.push_back({v[i], a[i], j[i]});
  return m;
}

void sync_plan(benchmark::State& state, ProfileKind kind) {
  Move m = arm_move();
  for (auto _ : state) {
    m.p1[3] += 1e-12;  // a different goal each time
    SyncProfile s(kind, m.p0, m.p1, m.limits);
    benchmark::DoNotOptimize(s.duration());
  }
}
BENCHMARK_CAPTURE(sync_plan, trapezoidal_7dof, ProfileKind::Trapezoidal);
BENCHMARK_CAPTURE(sync_plan, double_s_7dof, ProfileKind::DoubleS);
BENCHMARK_CAPTURE(sync_plan, quintic_7dof, ProfileKind::Quintic);

// Stretching one planned 7-axis motion to a longer duration (no allocation).
void sync_stretch(benchmark::State& state, ProfileKind kind) {
  const Move m = arm_move();
  SyncProfile s(kind, m.p0, m.p1, m.limits);
  const double T = s.duration();
  double f = 1.5;
  for (auto _ : state) {
    f = f > 2 ? 1.5 : f + 1e-3;
    s.stretch_to(f * T);
    benchmark::DoNotOptimize(s.duration());
  }
}
BENCHMARK_CAPTURE(sync_stretch, double_s_7dof, ProfileKind::DoubleS);

// One point of one axis, at times spread over the whole motion (all phases).
void sample_axis(benchmark::State& state, ProfileKind kind) {
  const Move m = arm_move();
  const SyncProfile s(kind, m.p0, m.p1, m.limits);
  const Profile& p = s.axis(1);
  const double T = p.duration(), dt = T * 0.0137;
  double t = 0;
  for (auto _ : state) {
    t += dt;
    if (t > T) t -= T;
    AxisState x = p.sample(t);
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK_CAPTURE(sample_axis, trapezoidal, ProfileKind::Trapezoidal);
BENCHMARK_CAPTURE(sample_axis, double_s, ProfileKind::DoubleS);
BENCHMARK_CAPTURE(sample_axis, quintic, ProfileKind::Quintic);

// All 7 axes at one time.
void sample_7dof(benchmark::State& state) {
  const Move m = arm_move();
  const SyncProfile s(ProfileKind::DoubleS, m.p0, m.p1, m.limits);
  AxisState out[7];
  const double T = s.duration(), dt = T * 0.0137;
  double t = 0;
  for (auto _ : state) {
    t += dt;
    if (t > T) t -= T;
    s.sample(t, out);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(sample_7dof);

}  // namespace

BENCHMARK_MAIN();
