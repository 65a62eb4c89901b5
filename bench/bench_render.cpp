// Offscreen rendering and video encoding (klimt::render): frames per second of the Panda with its
// visual meshes (135k triangles) at 640x480 and 1280x720 while it moves (every frame new poses,
// so the shadow map is redrawn too, as in a simulation video), the same with MSAA and without
// shadows or FXAA to show where the time goes, and H.264 / GIF encoding of 1280x720 frames at
// 30 fps. Levels of detail at their default (1 pixel) unless the name says otherwise.
// `items_per_second` is frames per second; `realtime` is encoding speed over 30 fps.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/render.hpp"

namespace {

using namespace klimt;

const std::string kPanda =
    std::string(KLIMT_SHARED_ROBOTS) + "/franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf";

// CPU time of the whole process (every llvmpipe and encoder thread), seconds.
double process_cpu() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

struct Panda {
  Model model = compile(load_robot(kPanda));
  Data data{model};
  Eigen::VectorXd q = model.q_initial;
  render::Frame frame;
  Panda() {
    q << 0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.8, 0.03;
    fk(model, data, q);
    frame = render::build_frame(model, data);
  }
  // The next pose of a slow motion of every joint.
  void step(int i) {
    for (int j = 0; j < 7; ++j) q[j] += 0.002 * ((i + j) % 7 - 3);
    fk(model, data, q);
    render::update_poses(frame, model, data);
  }
};

void render_panda(benchmark::State& state, int width, int height, render::RenderOptions options, bool moving) {
  Panda panda;
  render::Renderer renderer(width, height, options);
  const render::Camera camera = render::auto_frame(panda.frame, static_cast<double>(width) / height);
  render::Image image;
  renderer.render(panda.frame, camera, image);  // uploads the meshes
  int i = 0;
  const double cpu0 = process_cpu();
  for (auto _ : state) {
    if (moving) panda.step(i++);
    renderer.render(panda.frame, camera, image);
    benchmark::DoNotOptimize(image.pixels.data());
  }
  state.SetItemsProcessed(state.iterations());
  // All threads of the process together (with benchmark threads: per frame of all of them): on
  // two cores the frame rate cannot beat 2 / cpu_ms_per_frame.
  const double frames = static_cast<double>(state.iterations() * state.threads());
  const auto average = benchmark::Counter::kAvgThreads;
  state.counters["cpu_ms_per_frame"] = benchmark::Counter(1e3 * (process_cpu() - cpu0) / frames, average);
  std::size_t triangles = 0;
  for (const render::Item& item : panda.frame.items) triangles += item.mesh ? item.mesh->triangles() : 0;
  state.counters["triangles"] = benchmark::Counter(static_cast<double>(triangles), average);
  // What the last frame drew after the level-of-detail choice.
  state.counters["drawn"] = benchmark::Counter(static_cast<double>(renderer.last_stats().triangles), average);
  state.counters["shadow_drawn"] =
      benchmark::Counter(static_cast<double>(renderer.last_stats().shadow_triangles), average);
}

// The options of each case: the defaults but for the one field its name says.
using Options = render::RenderOptions;

BENCHMARK_CAPTURE(render_panda, 640x480, 640, 480, Options{}, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_panda, 1280x720, 1280, 720, Options{}, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_panda, 640x480_still, 640, 480, Options{}, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_panda, 640x480_full_detail, 640, 480, Options{.lod_pixels = 0}, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_panda, 640x480_lod_half_pixel, 640, 480, Options{.lod_pixels = 0.5}, true)->Unit(benchmark::kMillisecond)->UseRealTime();
// Two renderers on two threads, each drawing every other frame, as `klimt run` renders a video:
// one renderer's geometry work overlaps the other's rasterization.
BENCHMARK_CAPTURE(render_panda, 640x480_two_renderers, 640, 480, Options{}, true)
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Threads(2);
BENCHMARK_CAPTURE(render_panda, 640x480_no_shadows, 640, 480, Options{.shadow_map = -1}, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_panda, 640x480_no_fxaa, 640, 480, Options{.fxaa = false}, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_panda, 640x480_msaa4, 640, 480, Options{.samples = 4}, true)->Unit(benchmark::kMillisecond)->UseRealTime();

// Ten seconds of 30 fps video per iteration (300 frames, cycling through 30 different 1280x720
// pictures of the Panda orbiting), finish() (flushing the encoder, writing the file) included.
void encode(benchmark::State& state, const std::string& extension, const std::string& preset) {
  Panda panda;
  const int w = 1280, h = 720, n = 30, frames = 300;
  render::Renderer renderer(w, h);
  const render::Camera base = render::auto_frame(panda.frame, static_cast<double>(w) / h);
  std::vector<render::Image> images(n);
  for (int i = 0; i < n; ++i)
    renderer.render(panda.frame,
                    render::Camera::orbit(base.target, base.distance(), base.azimuth_deg() + 3.0 * i, base.elevation_deg()),
                    images[i]);
  const std::string path = (std::filesystem::temp_directory_path() / ("klimt_bench_encode" + extension)).string();
  render::VideoOptions options;
  if (!preset.empty()) options.preset = preset;
  const double cpu0 = process_cpu();
  for (auto _ : state) {
    render::VideoWriter video(path, w, h, options);
    for (int i = 0; i < frames; ++i) video.add(images[i % n]);
    video.finish();
  }
  std::filesystem::remove(path);
  state.SetItemsProcessed(state.iterations() * frames);
  state.counters["cpu_ms_per_frame"] = 1e3 * (process_cpu() - cpu0) / static_cast<double>(state.iterations() * frames);
  state.counters["realtime"] =
      benchmark::Counter(static_cast<double>(state.iterations() * frames) / 30.0, benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(encode, mp4_1280x720, std::string(".mp4"), std::string())->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(encode, mp4_1280x720_superfast, std::string(".mp4"), std::string("superfast"))
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(encode, gif_1280x720, std::string(".gif"), std::string())->Unit(benchmark::kMillisecond)->UseRealTime();

// The scene runner's loop: new poses, render, encode, for 1280x720 H.264 at 30 fps.
void render_and_encode(benchmark::State& state) {
  Panda panda;
  const int w = 1280, h = 720, n = 30;
  render::Renderer renderer(w, h);
  const render::Camera camera = render::auto_frame(panda.frame, static_cast<double>(w) / h);
  const std::string path = (std::filesystem::temp_directory_path() / "klimt_bench_loop.mp4").string();
  render::Image image;
  int i = 0;
  const double cpu0 = process_cpu();
  for (auto _ : state) {
    render::VideoWriter video(path, w, h);
    for (int k = 0; k < n; ++k) {
      panda.step(i++);
      renderer.render(panda.frame, camera, image);
      video.add(image);
    }
    video.finish();
  }
  std::filesystem::remove(path);
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["cpu_ms_per_frame"] = 1e3 * (process_cpu() - cpu0) / static_cast<double>(state.iterations() * n);
}

BENCHMARK(render_and_encode)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
