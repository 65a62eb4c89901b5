// Forward kinematics of the PUMA 560 and the UR5 (all frames).
#include <benchmark/benchmark.h>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"

namespace {

void fk_all(benchmark::State& state, const std::string& path) {
  const klimt::Model m = klimt::compile(klimt::load_robot(path));
  klimt::Data d(m);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(m.nq, 0.3);
  for (auto _ : state) {
    q[0] += 1e-9;
    klimt::fk(m, d, q);
    benchmark::DoNotOptimize(d.X_WB.back());
  }
}

BENCHMARK_CAPTURE(fk_all, puma560, std::string(KLIMT_SOURCE_DIR) + "/assets/robots/puma560.yaml");
BENCHMARK_CAPTURE(fk_all, ur5, std::string(KLIMT_SHARED_ROBOTS) + "/ur5/ur_description/urdf/ur5.urdf");

}  // namespace

BENCHMARK_MAIN();
