// Planning benchmarks: a LIN through IK at 1 kHz for about 1 s of motion on the UR5, and a
// synchronised PTP of the same robot.
#include <benchmark/benchmark.h>

#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/trajectory.hpp"

namespace {

klimt::Model ur5() {
  klimt::set_warning_handler([](const std::string&) {});
  klimt::Model m = klimt::compile(klimt::load_robot(std::string(KLIMT_SHARED_ROBOTS) + "/ur5/ur_description/urdf/ur5.urdf"));
  klimt::set_warning_handler({});
  return m;
}

const Eigen::VectorXd& start() {
  static const Eigen::VectorXd q = (Eigen::VectorXd(6) << 0.0, -1.3, 1.4, -1.7, -1.57, 0.0).finished();
  return q;
}

// 0.2 m at 0.25 m/s with 1 m/s^2 (about 1 s; longer where a joint's limits slow it down).
void lin_1khz(benchmark::State& state) {
  const klimt::Model m = ur5();
  klimt::Data d(m);
  klimt::fk(m, d, start());
  const Eigen::Vector3d p = d.X_WB[m.body_index("tool0")].translation() + Eigen::Vector3d(0.2, 0, 0);
  klimt::Motion lin;
  lin.kind = klimt::Motion::Kind::Lin;
  lin.label = "lin";
  lin.goal = klimt::CartesianGoal{p, Eigen::Quaterniond::Identity(), false};
  lin.speed = 0.25;
  lin.accel = 1.0;
  klimt::PlanOptions o;
  o.frame = "tool0";
  o.rate = 1000;
  const std::vector<klimt::Motion> motions{lin};
  for (auto _ : state) benchmark::DoNotOptimize(klimt::plan(m, motions, start(), o).duration());
  const double duration = klimt::plan(m, motions, start(), o).duration();
  state.SetLabel(std::to_string(duration) + " s of motion, " + std::to_string(static_cast<int>(duration * 1000) + 1) + " IK samples");
}
BENCHMARK(lin_1khz)->Unit(benchmark::kMillisecond);

void ptp_plan(benchmark::State& state) {
  const klimt::Model m = ur5();
  klimt::Motion ptp;
  ptp.kind = klimt::Motion::Kind::Ptp;
  ptp.label = "ptp";
  const double goal[6] = {0.5, -1.2, 1.0, 0.2, -0.5, 1.5};
  for (int i = 0; i < 6; ++i) ptp.joints.emplace_back(i, goal[i]);
  klimt::PlanOptions o;
  o.frame = "tool0";
  for (auto _ : state) benchmark::DoNotOptimize(klimt::plan(m, {ptp}, start(), o).duration());
}
BENCHMARK(ptp_plan)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
