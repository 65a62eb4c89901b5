// Inverse dynamics (RNEA), the mass matrix (CRBA) and forward dynamics of the UR5, the PUMA 560
// and the Panda with its hand (a coupled finger), at configurations cycled from a fixed set; for
// profiling (klimt-compare holds the peer comparisons).
#include <benchmark/benchmark.h>

#include <random>

#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"

namespace {

struct Fixture {
  klimt::Model m;
  std::vector<Eigen::VectorXd> qs;
  explicit Fixture(const std::string& path) : m(klimt::compile(klimt::load_robot(path))) {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    for (int s = 0; s < 64; ++s) {
      Eigen::VectorXd q(m.nq);
      for (int k = 0; k < m.nq; ++k) q[k] = u(rng);
      qs.push_back(q);
    }
  }
};

const std::string kUr5 = std::string(KLIMT_SHARED_ROBOTS) + "/ur5/ur_description/urdf/ur5.urdf";
const std::string kPuma = std::string(KLIMT_SOURCE_DIR) + "/assets/robots/puma560.yaml";
// The Panda with its hand: the second finger a coupling (dependent joint).
const std::string kPanda =
    std::string(KLIMT_SHARED_ROBOTS) + "/franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf";

void rnea(benchmark::State& state, const std::string& path) {
  const Fixture f(path);
  klimt::Data d(f.m);
  Eigen::VectorXd tau(f.m.nv);
  long i = 0;
  for (auto _ : state) {
    klimt::rnea(f.m, d, f.qs[i & 63], f.qs[(i + 1) & 63], f.qs[(i + 2) & 63], tau);
    benchmark::DoNotOptimize(tau.data());
    ++i;
  }
}

void crba(benchmark::State& state, const std::string& path) {
  const Fixture f(path);
  klimt::Data d(f.m);
  Eigen::MatrixXd M(f.m.nv, f.m.nv);
  long i = 0;
  for (auto _ : state) {
    klimt::crba(f.m, d, f.qs[i & 63], M);
    benchmark::DoNotOptimize(M.data());
    ++i;
  }
}

void forward_dynamics(benchmark::State& state, const std::string& path) {
  const Fixture f(path);
  klimt::Data d(f.m);
  Eigen::VectorXd a(f.m.nv);
  long i = 0;
  for (auto _ : state) {
    klimt::forward_dynamics(f.m, d, f.qs[i & 63], f.qs[(i + 1) & 63], f.qs[(i + 2) & 63], a);
    benchmark::DoNotOptimize(a.data());
    ++i;
  }
}

BENCHMARK_CAPTURE(rnea, ur5, kUr5);
BENCHMARK_CAPTURE(rnea, puma560, kPuma);
BENCHMARK_CAPTURE(rnea, panda_hand, kPanda);
BENCHMARK_CAPTURE(crba, ur5, kUr5);
BENCHMARK_CAPTURE(crba, panda_hand, kPanda);
BENCHMARK_CAPTURE(forward_dynamics, ur5, kUr5);
BENCHMARK_CAPTURE(forward_dynamics, panda_hand, kPanda);

}  // namespace

BENCHMARK_MAIN();
