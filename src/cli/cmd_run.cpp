// klimt run [SCENE] [-o DIR] [--size WxH] [--fps N] [--no-video] [--no-plots] [--gif] [--frames] [--no-keyframes] [--no-replay]
//           [--quiet | --json] [--check]
#include <malloc.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <fstream>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/scene.hpp"

namespace klimt::cli {
namespace {

// "[#########.........]  45%  4.5 / 10.0 s simulated  3.9 s wall  ETA 4.8 s" on one line.
void progress_bar(const RunProgress& p) {
  const double f = p.total_time > 0 ? std::min(1.0, p.sim_time / p.total_time) : 1.0;
  const int width = 28, done = static_cast<int>(std::lround(f * width));
  std::string bar(static_cast<size_t>(done), '#');
  bar += std::string(static_cast<size_t>(width - done), '.');
  char eta[32] = "";
  if (f > 0.01 && f < 1) std::snprintf(eta, sizeof eta, "  ETA %.1f s", p.wall_time * (1 - f) / f);
  std::fprintf(stderr, "\r[%s] %3d%%  %.1f / %.1f s simulated  %.1f s wall%s   ", bar.c_str(), static_cast<int>(f * 100), p.sim_time,
               p.total_time, p.wall_time, eta);
  std::fflush(stderr);
}

// llvmpipe allocates and frees its binning memory every frame, and so do the image and video
// buffers: glibc's default gives it back to the kernel each time and pays page faults for it
// again (a third of the run's CPU time in system time on a 2-core VM). Keep freed memory.
void keep_freed_memory() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_TOP_PAD, 64 << 20);
}

// SIGINT/SIGTERM during a run: the handler only records the signal; the run asks for it after
// every step (RunOptions::stop) and unwinds, which removes its temporary output folder and joins
// the rendering and encoding threads. A second signal ends the process at once.
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int sig) {
  if (g_signal) _exit(128 + sig);
  g_signal = sig;
}

// The process's resident memory (/proc/self/statm), bytes.
double resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

// The guards of one run: the signal, the wall-clock limit and the memory limit (read at most
// every 50 ms: /proc costs a system call).
std::function<std::string()> run_guard(double timeout_s, double max_memory_mb) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  auto last_memory = std::make_shared<Clock::time_point>(start);
  return [=]() -> std::string {
    if (g_signal) return std::string("interrupted by ") + (g_signal == SIGINT ? "SIGINT" : "SIGTERM");
    const Clock::time_point now = Clock::now();
    if (timeout_s > 0 && std::chrono::duration<double>(now - start).count() > timeout_s)
      return "stopped by --timeout " + format_number(timeout_s) + " s";
    if (max_memory_mb > 0 && now - *last_memory > std::chrono::milliseconds(50)) {
      *last_memory = now;
      const double mb = resident_bytes() / (1 << 20);
      if (mb > max_memory_mb)
        return "stopped by --max-memory " + format_number(max_memory_mb) + " MB (the run holds " +
               format_number(std::round(mb)) + " MB)";
    }
    return {};
  };
}

// scenes/demo.yaml of the working directory (a checkout), else the installed one (found from the
// executable's own path, PREFIX/bin/../share/klimt/scenes, so that a moved install still finds
// it), else the source tree's the binary was built from.
std::string default_scene() {
  if (std::filesystem::exists("scenes/demo.yaml")) return "scenes/demo.yaml";
#ifdef KLIMT_INSTALLED_SCENES
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed =
        (exe.parent_path() / KLIMT_INSTALLED_SCENES / "demo.yaml").lexically_normal();
    if (std::filesystem::exists(installed, ec)) return installed.string();
  }
#endif
#ifdef KLIMT_DEFAULT_SCENE
  if (std::filesystem::exists(KLIMT_DEFAULT_SCENE)) return KLIMT_DEFAULT_SCENE;
#endif
  return "scenes/demo.yaml";
}

struct RunArgs {
  Globals globals;
  std::string scene, output, size;
  double fps = 0;
  bool no_video = false, no_plots = false, gif = false, frames = false, no_keyframes = false, no_replay = false, quiet = false, json = false, check = false;
  double timeout = 0, max_memory = 0;
};

// --check: read, assemble and plan; print one line.
int check_scene(const Scene& s, const RunArgs& a) {
  LoadOptions load;
  load.package_path = a.globals.package_path;
  const Assembly assembly = assemble(s, load);
  const ScenePlan p = plan_scene(s, assembly);
  if (!a.quiet)
    std::printf("%s: %zu robots, %d independent joints, %zu objects, %zu program entries, %.2f s planned\n",
                s.name.c_str(), s.robots.size(), assembly.model.nv, s.objects.size(), s.program.size(), p.duration);
  return 0;
}

RunOptions run_options(const RunArgs& a) {
  RunOptions o;
  o.output_dir = a.output;
  o.load.package_path = a.globals.package_path;
  if (a.no_video) o.video = false;
  if (a.no_plots) o.plots = false;
  if (a.gif) o.gif = true;
  if (a.frames) o.frames = true;
  if (a.no_keyframes) o.keyframes = false;
  if (a.no_replay) o.replay = false;
  if (a.fps > 0) o.fps = a.fps;
  if (!a.size.empty()) {
    int w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(a.size.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 16 || h < 16 || w > 7680 || h > 4320)
      throw Error("--size '" + a.size + "': expected WIDTHxHEIGHT, e.g. 1280x720 (16x16 to 7680x4320)");
    o.width = w;
    o.height = h;
  }
  return o;
}

void print_summary(const Scene& s, const RunResult& r) {
  const nlohmann::json report = nlohmann::json::parse(r.report_json);
  std::printf("%s: %.2f s simulated in %.2f s wall (real-time factor %.2f)\n", s.name.c_str(), r.duration, r.wall_time,
              r.real_time_factor);
  const auto& g = report["grasp_success"];
  if (!g.is_null()) std::printf("grasp success: %s\n", g.get<bool>() ? "yes" : "NO");
  std::printf("max tracking error %.3g, torques %s their limits, %zu saturation events\n",
              report["overall"]["max_tracking_error"].get<double>(),
              report["overall"]["torque_within_limits"].get<bool>() ? "within" : "BEYOND",
              report["overall"]["saturation_events"].size());
  std::string files;
  for (const std::string& f : r.files) files += (files.empty() ? "" : ", ") + f;
  std::printf("%s/: %s", r.output_dir.c_str(), files.c_str());
  if (r.video_frames > 0) std::printf(" (%d frames)", r.video_frames);
  std::printf("\n");
}

int run_run(const RunArgs& a) {
  const std::string path = a.scene.empty() ? default_scene() : a.scene;
  if (a.check) return check_scene(read_scene(path), a);
  // Before the scene is read, so that a signal while it is read and planned is seen too.
  struct sigaction act {};
  act.sa_handler = on_stop_signal;
  sigemptyset(&act.sa_mask);
  struct sigaction old_int {}, old_term {};
  sigaction(SIGINT, &act, &old_int);
  sigaction(SIGTERM, &act, &old_term);
  const Scene s = read_scene(path);
  RunOptions o = run_options(a);
  const bool bar = !a.quiet && isatty(STDERR_FILENO);
  if (bar) o.progress = progress_bar;
  o.stop = run_guard(a.timeout, a.max_memory);
  keep_freed_memory();
  RunResult r;
  try {
    r = run_scene(s, o);
  } catch (const Error& e) {
    if (bar) std::fprintf(stderr, "\n");  // end the progress bar's line before the error
    if (!g_signal) throw;
    std::fprintf(stderr, "error: %s\n", e.what());
    return 128 + g_signal;  // as a shell reports a process ended by the signal
  } catch (...) {
    if (bar) std::fprintf(stderr, "\n");
    throw;
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (bar) std::fprintf(stderr, "\n");
  if (a.json) std::cout << r.report_json;
  else if (!a.quiet) print_summary(s, r);
  return 0;
}

}  // namespace

void add_run(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand(
      "run", "Run a scene: assemble, plan, simulate, render; write a video, plots, a CSV and a report");
  auto a = std::make_shared<RunArgs>();
  sub->add_option("SCENE", a->scene, "Scene file (default: scenes/demo.yaml)");
  sub->add_option("-o,--output", a->output, "Output folder (default: out/SCENE_NAME)");
  sub->add_option("--size", a->size, "Video size WIDTHxHEIGHT (default: the scene's, else 1280x720)");
  sub->add_option("--fps", a->fps, "Video frames per second (default: the scene's, else 30)")
      ->check(CLI::Range(0.1, 240.0));
  sub->add_flag("--no-video", a->no_video, "Render no video");
  sub->add_flag("--no-plots", a->no_plots, "Write no plots");
  sub->add_flag("--gif", a->gif, "Write video.gif as well");
  sub->add_flag("--frames", a->frames, "Write every frame as frames/frame_NNNNN.png as well");
  sub->add_flag("--no-keyframes", a->no_keyframes, "Write no keyframes/NN.png (written by default, with or without the video)");
  sub->add_flag("--no-replay", a->no_replay, "Write no replay.glb (the run as animated glTF)");
  auto* q = sub->add_flag("--quiet", a->quiet, "Print nothing but errors and warnings");
  auto* j = sub->add_flag("--json", a->json, "Print report.json to standard output");
  q->excludes(j);
  sub->add_option("--timeout", a->timeout,
                  "Stop the run after this many seconds of wall-clock time (nothing is written)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--max-memory", a->max_memory,
                  "Stop the run when the process holds more than this many MB of memory (nothing is written)")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--check", a->check,
                "Only read, assemble and plan the scene (with its collision check); write nothing");
  bind_run(sub, action, a, run_run);
}

}  // namespace klimt::cli
