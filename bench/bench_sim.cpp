// sim::World::step of the Panda with its hand holding a pose (gravity torques, no contacts), and
// Simulation::step tracking it with computed torque: for profiling the simulator's step
// (klimt-compare holds the comparisons with bare Bullet and MuJoCo).
#include <benchmark/benchmark.h>

#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "klimt/sim.hpp"

namespace {

const std::string kPanda =
    std::string(KLIMT_SHARED_ROBOTS) + "/franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf";

klimt::Model panda() {
  klimt::set_warning_handler([](const std::string&) {});
  klimt::Model m = klimt::compile(klimt::load_robot(kPanda));
  klimt::set_warning_handler({});
  return m;
}

// The middle of every joint's range.
Eigen::VectorXd mid(const klimt::Model& m) {
  Eigen::VectorXd q = m.q_initial;
  for (int k = 0; k < m.nq; ++k) {
    const klimt::JointInfo& j = m.joints[m.independent[k]];
    if (std::isfinite(j.lower) && std::isfinite(j.upper)) q[k] = 0.5 * (j.lower + j.upper);
  }
  return q;
}

void world_step(benchmark::State& state) {
  const klimt::Model m = panda();
  klimt::sim::WorldOptions wo;
  wo.ground = false;
  klimt::sim::World w(m, wo);
  const Eigen::VectorXd q = mid(m), zero = Eigen::VectorXd::Zero(m.nv);
  klimt::Data d(m);
  Eigen::VectorXd tau(m.nv);
  klimt::rnea(m, d, q, zero, zero, tau);
  w.set_torque(tau);
  long steps = 0;
  for (auto _ : state) {
    if (++steps % 1000 == 0) w.set_state(q, zero);  // back before the open-loop balance drifts
    w.step();
  }
}

void simulation_step(benchmark::State& state) {
  const klimt::Model m = panda();
  klimt::sim::WorldOptions wo;
  wo.ground = false;
  klimt::sim::World w(m, wo);
  w.set_state(mid(m), Eigen::VectorXd::Zero(m.nv));
  klimt::sim::Simulation s(w, {});
  s.follow(static_cast<const klimt::Trajectory*>(nullptr));  // hold the present pose
  for (auto _ : state) s.step();
}

BENCHMARK(world_step);
BENCHMARK(simulation_step);

}  // namespace

BENCHMARK_MAIN();
