// Google Benchmark: reading CAD geometry (issue 12). The PA10 (VRML97, 11 files with Inlines) and
// the Barrett WAM (12 Inventor files) through klimt's mesh loader on Coin3D, against assimp's
// load of the same triangles exported to binary STL (one STL per file), in the same run:
//   CadLoad/<model>        klimt::io::read_mesh_file of the VRML / Inventor files (Coin, cache cleared)
//   StlKlimt/<model>       the same loader on the STL files (assimp, with klimt's post-processing)
//   StlAssimp/<model>      a bare Assimp::Importer::ReadFile (Triangulate | JoinIdenticalVertices)
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <benchmark/benchmark.h>

#include <assimp/Importer.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cad/scene.hpp"
#include "io/mesh_file.hpp"

namespace fs = std::filesystem;
using klimt::io::MeshData;

namespace {

const std::string kCad = std::string(KLIMT_SHARED_ROBOTS) + "/../cad/";

std::vector<std::string> files(int model) {
  if (model == 0) return {kCad + "openhrp3_PA10/pa10.main.wrl"};  // its Inlines come with it
  std::vector<std::string> out;
  for (const char* f : {"WAM/wam0.iv", "WAM/wam1.iv", "WAM/wam2.iv", "WAM/wam3.iv", "WAM/wam4.iv", "WAM/wam5.iv",
                        "WAM/wam6.iv", "WAM/wam7_nohand.iv", "barrett/palm.iv", "barrett/link1.iv",
                        "barrett/link2.iv", "barrett/link3.iv"})
    out.push_back(kCad + "openrave_BarrettWAM/models/" + f);
  return out;
}

void write_stl(const std::string& path, const MeshData& m) {
  std::string out(80, '\0');
  const auto n = static_cast<std::uint32_t>(m.triangles());
  out.append(reinterpret_cast<const char*>(&n), 4);
  for (std::size_t t = 0; t < m.triangles(); ++t) {
    const Eigen::Vector3f a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
                          c = m.positions[m.indices[3 * t + 2]];
    const Eigen::Vector3f normal = (b - a).cross(c - a).normalized();
    for (const Eigen::Vector3f& v : {normal, a, b, c}) out.append(reinterpret_cast<const char*>(v.data()), 12);
    out.append(2, '\0');
  }
  std::ofstream(path, std::ios::binary) << out;
}

// The same triangles as STL files, written once into a temporary folder.
std::vector<std::string> stl_files(int model) {
  static std::vector<std::string> made[2];
  if (!made[model].empty()) return made[model];
  const fs::path dir = fs::temp_directory_path() / ("klimt_bench_cad_" + std::to_string(model));
  fs::create_directories(dir);
  int i = 0;
  for (const std::string& f : files(model)) {
    const std::string stl = (dir / (std::to_string(i++) + ".stl")).string();
    write_stl(stl, klimt::io::read_mesh_file(f));
    made[model].push_back(stl);
  }
  return made[model];
}

void set_label(benchmark::State& state, int model, std::size_t triangles) {
  state.SetLabel(std::string(model == 0 ? "pa10" : "wam") + ", " + std::to_string(triangles) + " triangles");
}

void CadLoad(benchmark::State& state) {
  const int model = static_cast<int>(state.range(0));
  std::size_t triangles = 0;
  for (auto _ : state) {
    klimt::cad::clear_document_cache();
    triangles = 0;
    for (const std::string& f : files(model)) triangles += klimt::io::read_mesh_file(f).triangles();
    benchmark::DoNotOptimize(triangles);
  }
  set_label(state, model, triangles);
}

void StlKlimt(benchmark::State& state) {
  const int model = static_cast<int>(state.range(0));
  const std::vector<std::string> stl = stl_files(model);
  std::size_t triangles = 0;
  for (auto _ : state) {
    triangles = 0;
    for (const std::string& f : stl) triangles += klimt::io::read_mesh_file(f).triangles();
    benchmark::DoNotOptimize(triangles);
  }
  set_label(state, model, triangles);
}

void StlAssimp(benchmark::State& state) {
  const int model = static_cast<int>(state.range(0));
  const std::vector<std::string> stl = stl_files(model);
  std::size_t triangles = 0;
  for (auto _ : state) {
    triangles = 0;
    for (const std::string& f : stl) {
      Assimp::Importer importer;
      const aiScene* s = importer.ReadFile(f, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
      for (unsigned m = 0; s && m < s->mNumMeshes; ++m) triangles += s->mMeshes[m]->mNumFaces;
    }
    benchmark::DoNotOptimize(triangles);
  }
  set_label(state, model, triangles);
}

}  // namespace

BENCHMARK(CadLoad)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(StlKlimt)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(StlAssimp)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
