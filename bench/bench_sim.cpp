// sim::World::step of the Panda with its hand holding a pose (gravity torques, no contacts), of a
// work cell of two Pandas doing the same side by side (two multibodies; issue 11 asks for at most
// 2.2 times the one Panda's step), and Simulation::step tracking the pose with computed torque:
// for profiling the simulator's step (klimt-compare holds the comparisons with bare Bullet and
// MuJoCo).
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

// Two Pandas 1 m apart, as a scene's work cell is assembled: the second mounted on an RTCP of
// the world (mount() prefixes its clashing names).
klimt::Model two_pandas() {
  klimt::set_warning_handler([](const std::string&) {});
  klimt::Chain cell = klimt::load_robot(kPanda);
  klimt::Chain right = cell;
  right.name = "right";
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0, 1, 0);
  const klimt::Attribute at = klimt::Attribute::from_origin(klimt::Origin::from_transform(X));
  for (klimt::Base& b : right.bases) b.attribute = klimt::Attribute::compose(at, b.attribute);
  cell.bases.push_back({"right@world", klimt::Attribute{}, 0});
  cell.end_effectors.push_back({"right@world", klimt::EndEffectorKind::RTCP, 0});
  klimt::Model m = klimt::compile(klimt::mount(cell, "right@world", right));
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

void world_step(benchmark::State& state, const klimt::Model& m) {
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

void world_step_panda(benchmark::State& state) { world_step(state, panda()); }
void world_step_two_pandas(benchmark::State& state) {
  const klimt::Model m = two_pandas();
  if (klimt::sim::World(m).stats().multibodies != 2) state.SkipWithError("the cell is not two multibodies");
  world_step(state, m);
}

BENCHMARK(world_step_panda);
BENCHMARK(world_step_two_pandas);
BENCHMARK(simulation_step);

}  // namespace

BENCHMARK_MAIN();
