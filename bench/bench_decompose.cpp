// Mesh colliders of convex pieces (issue 11): the first load of the Robotiq 2F-85's collision
// meshes (read, decompose with HACD, write the cache file) against a load from the cache, and the
// ratio of the two (the target is at most 5%). Its collision meshes are convex already (one hull
// each); its visual meshes, the colliders of a link without collision geometry, are concave and
// really decomposed: the same pair for them. Then World::step of the UR5 with the Robotiq
// (scenes/ur5_robotiq.yaml, no gravity: it stays at its start) with static boxes in its forearm
// (a decomposed mesh: 9 pieces) and between the finger pads, its meshes as single hulls and as
// pieces: what the decomposition costs a step with contacts.
//
//   build/bench/bench_decompose [--benchmark_min_time=...]
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "klimt/io.hpp"
#include "klimt/scene.hpp"
#include "klimt/sim.hpp"
#include "sim/decompose.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kMeshes = std::string(KLIMT_SHARED_ROBOTS) + "/robotiq_2f85/robotiq_2f_85_gripper_visualization/meshes/";

using MeshList = std::vector<std::pair<std::string, Eigen::Vector3d>>;

// The gripper's meshes at the URDF's scale (the DAE files are in millimetres).
MeshList meshes(bool visual) {
  MeshList out;
  const std::string dir = kMeshes + (visual ? "visual/" : "collision/");
  for (const char* name : {"robotiq_arg2f_85_inner_finger.dae", "robotiq_arg2f_85_inner_knuckle.dae",
                           "robotiq_arg2f_85_outer_finger.dae", "robotiq_arg2f_85_outer_knuckle.dae"})
    out.emplace_back(dir + name, Eigen::Vector3d::Constant(0.001));
  if (visual) out.emplace_back(dir + "robotiq_arg2f_85_base_link.dae", Eigen::Vector3d::Constant(0.001));
  else out.emplace_back(dir + "robotiq_arg2f_base_link.stl", Eigen::Vector3d::Ones());
  return out;
}

// A cache folder of the benchmark's own, removed at the end.
const fs::path& cache_root() {
  static const fs::path root = [] {
    std::string pattern = (fs::temp_directory_path() / "klimt-bench-decompose_XXXXXX").string();
    if (!::mkdtemp(pattern.data())) std::abort();
    return fs::path(pattern);
  }();
  return root;
}

void load_all(const MeshList& list) {
  for (const auto& [path, scale] : list)
    benchmark::DoNotOptimize(klimt::sim::mesh_pieces(path, scale, klimt::MeshCollider::Auto, {}, path));
}

void first_load(benchmark::State& state, bool visual) {
  const MeshList list = meshes(visual);
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(cache_root() / "colliders");
    state.ResumeTiming();
    load_all(list);
  }
}

void cached_load(benchmark::State& state, bool visual) {
  const MeshList list = meshes(visual);
  load_all(list);  // the cache files
  const long hits = klimt::sim::collider_cache_stats().hits;
  long loads = 0;
  for (auto _ : state) {
    load_all(list);
    loads += static_cast<long>(list.size());
  }
  if (klimt::sim::collider_cache_stats().hits - hits != loads) state.SkipWithError("a load missed the cache");
}

// The UR5 with the Robotiq as scenes/ur5_robotiq.yaml assembles it, static 4 cm boxes at the
// forearm's origin and between the finger pads (contacts in every step).
void sim_step(benchmark::State& state, klimt::MeshCollider collider) {
  klimt::set_warning_handler([](const std::string&) {});
  klimt::Scene scene = klimt::read_scene(std::string(KLIMT_SOURCE_DIR) + "/scenes/ur5_robotiq.yaml");
  for (klimt::SceneRobot& r : scene.robots) r.collider = collider;
  const klimt::Assembly a = klimt::assemble(scene);
  klimt::set_warning_handler({});
  klimt::sim::WorldOptions wo;
  wo.gravity.setZero();
  klimt::sim::World w(a.model, wo);
  w.set_state(a.q_start, Eigen::VectorXd::Zero(a.model.nv));
  auto body = [&](const std::string& part) {
    for (int b = 0; b < static_cast<int>(a.model.bodies.size()); ++b)
      if (a.model.bodies[b].name.find(part) != std::string::npos) return b;
    return -1;
  };
  const int left = body("left_inner_finger_pad"), right = body("right_inner_finger_pad"), forearm = body("forearm");
  if (left < 0 || right < 0 || forearm < 0) {
    state.SkipWithError("no finger pads or forearm in the model");
    return;
  }
  klimt::sim::ObjectSpec box;
  box.geometry.kind = klimt::Geometry::Kind::Box;
  box.geometry.size = Eigen::Vector3d::Constant(0.04);
  box.mass = 0;
  box.name = "between_pads";
  box.pose.translation() = 0.5 * (w.body_pose(left).translation() + w.body_pose(right).translation());
  w.add_object(box);
  box.name = "in_forearm";
  box.pose.translation() = w.body_pose(forearm).translation();
  w.add_object(box);
  const Eigen::VectorXd q = a.q_start, zero = Eigen::VectorXd::Zero(a.model.nv);
  long steps = 0;
  for (auto _ : state) {
    if (++steps % 200 == 0) w.set_state(q, zero);  // pushed by the boxes: back to the start
    w.step();
  }
  w.set_state(q, zero);
  w.step();
  state.counters["contacts"] = static_cast<double>(w.contacts().size());
}

// Collects each benchmark's time per iteration to print the ratio after the table.
class Reporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs)
      if (r.run_type == Run::RT_Iteration) times[r.benchmark_name()] = r.GetAdjustedRealTime();
    ConsoleReporter::ReportRuns(runs);
  }
  std::map<std::string, double> times;
};

}  // namespace

int main(int argc, char** argv) {
  ::setenv("KLIMT_CACHE_DIR", cache_root().c_str(), 1);
  // The pieces of each mesh, once.
  MeshList all = meshes(false);
  for (const auto& m : meshes(true)) all.push_back(m);
  for (const auto& [path, scale] : all) {
    const klimt::sim::MeshPieces m = klimt::sim::mesh_pieces(path, scale, klimt::MeshCollider::Auto, {}, path);
    double v = 0;
    for (const klimt::sim::ConvexPiece& p : m.pieces) v += p.volume;
    std::printf("%-10s %-36s %2zu piece(s)  mesh/hull volume %.3f  pieces/mesh volume %.3f\n",
                fs::path(path).parent_path().filename().c_str(), fs::path(path).filename().c_str(), m.pieces.size(),
                m.hull_volume > 0 ? m.mesh_volume / m.hull_volume : 0.0, m.mesh_volume > 0 ? v / m.mesh_volume : 0.0);
  }
  benchmark::RegisterBenchmark("first_load/robotiq_2f85_collision", first_load, false)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("cached_load/robotiq_2f85_collision", cached_load, false)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("first_load/robotiq_2f85_visual", first_load, true)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("cached_load/robotiq_2f85_visual", cached_load, true)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("world_step/ur5_robotiq/hull", sim_step, klimt::MeshCollider::Hull)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("world_step/ur5_robotiq/pieces", sim_step, klimt::MeshCollider::Auto)->Unit(benchmark::kMicrosecond);
  benchmark::Initialize(&argc, argv);
  Reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const auto& t = reporter.times;
  auto ratio = [&](const char* a, const char* b, const char* what) {
    if (t.count(a) && t.count(b) && t.at(b) > 0) std::printf("%s: %.2f%%\n", what, 100 * t.at(a) / t.at(b));
  };
  ratio("cached_load/robotiq_2f85_collision", "first_load/robotiq_2f85_collision", "collision meshes: cached load / first load (target <= 5%)");
  ratio("cached_load/robotiq_2f85_visual", "first_load/robotiq_2f85_visual", "visual meshes: cached load / first load (target <= 5%)");
  ratio("world_step/ur5_robotiq/pieces", "world_step/ur5_robotiq/hull", "step with pieces / step with hulls");
  std::error_code ec;
  fs::remove_all(cache_root(), ec);
  return 0;
}
