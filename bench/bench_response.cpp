// Dynamic response testing: `--modes` (linearisation and the generalized eigenproblem) per
// operating point of a 7-DoF arm (klimt's seven_dof and the Franka Panda), and a 10 s chirp
// response of the Panda simulated with Bullet, against real time.
#include <benchmark/benchmark.h>

#include <random>

#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/response.hpp"

namespace {

klimt::Model load(const std::string& path) {
  klimt::set_warning_handler([](const std::string&) {});
  klimt::Model m = klimt::compile(klimt::load_robot(path));
  klimt::set_warning_handler({});
  return m;
}

klimt::Model panda() {
  return load(std::string(KLIMT_SHARED_ROBOTS) + "/franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf");
}

// A pose of the Panda inside its limits, fingers half open.
Eigen::VectorXd panda_pose(const klimt::Model& m) {
  Eigen::VectorXd q = m.q_initial;
  q.head(8) << 0, -0.3, 0, -2.0, 0, 1.6, 0.8, 0.02;
  return q;
}

// Random poses inside the limits, drawn once; each iteration analyses the next.
void modes_per_pose(benchmark::State& state, const klimt::Model& m, const std::string& joint, Eigen::VectorXd base) {
  std::mt19937 rng(5);
  std::vector<Eigen::VectorXd> poses;
  for (int k = 0; k < 64; ++k) {
    Eigen::VectorXd q = base;
    for (int ji : m.independent) {
      const klimt::JointInfo& j = m.joints[ji];
      const double lo = std::max(j.lower, -2.5) + 1e-3, hi = std::min(j.upper, 2.5) - 1e-3;
      q[j.iq] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    poses.push_back(q);
  }
  klimt::response::Options o;
  o.joint = joint;
  size_t i = 0;
  for (auto _ : state) {
    o.q0 = poses[i++ % poses.size()];
    const klimt::response::Result r = klimt::response::analyse(m, o);
    benchmark::DoNotOptimize(r.modes.front().f_hz);
  }
  state.SetLabel(std::to_string(m.nv) + " coordinates");
}

void modes_seven_dof(benchmark::State& state) {
  const klimt::Model m = load(std::string(KLIMT_SOURCE_DIR) + "/assets/robots/seven_dof.yaml");
  modes_per_pose(state, m, "shoulder_pitch", m.q_initial);
}
BENCHMARK(modes_seven_dof)->Unit(benchmark::kMicrosecond);

void modes_panda(benchmark::State& state) {
  const klimt::Model m = panda();
  modes_per_pose(state, m, "panda_joint2", panda_pose(m));
}
BENCHMARK(modes_panda)->Unit(benchmark::kMicrosecond);

// A 10 s logarithmic chirp from 1 to 40 Hz on the Panda's shoulder under PD at 1 kHz, with 1 s
// of settling: the Bullet run and every measurement; the counter is simulated over wall time.
void chirp_panda_10s(benchmark::State& state) {
  const klimt::Model m = panda();
  klimt::response::Options o;
  o.joint = "panda_joint2";
  o.q0 = panda_pose(m);
  o.excitation = klimt::response::parse_excitation("chirp:1:40:0.002");
  o.duration = 10;
  double simulated = 0, wall = 0;
  for (auto _ : state) {
    const klimt::response::Result r = klimt::response::run(m, o);
    simulated += r.simulated;
    wall += r.wall_time;
    benchmark::DoNotOptimize(r.frequency->points.size());
  }
  state.counters["real_time_factor_sim"] = simulated / wall;
  state.counters["simulated_s"] = simulated / static_cast<double>(state.iterations());
}
BENCHMARK(chirp_panda_10s)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
