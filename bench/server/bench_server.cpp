// klimt serve over the wire (issue 16): round trips of get_state and step(1), steps per second in
// step(100) calls against the same loop in this process, 640x480 frames per second, and
// throughput with 1, 4 and 16 clients. Starts its own server on a free loopback port unless
// given --address HOST:PORT. A plain program (not Google Benchmark): each figure is one timed
// loop, printed as a table and as JSON (--json).
//
//   build/bench/server/bench_server [--address A] [--json]
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "klimt/client.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/render.hpp"
#include "klimt/sim.hpp"

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;
const std::string kArm = "robots/industrial6.yaml";

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

struct Latency {
  double median_us = 0, p99_us = 0;
};

Latency measure(int n, const std::function<void()>& call) {
  for (int i = 0; i < n / 10; ++i) call();  // warm-up
  std::vector<double> us(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    call();
    us[static_cast<std::size_t>(i)] = seconds(t0, Clock::now()) * 1e6;
  }
  std::sort(us.begin(), us.end());
  return {us[us.size() / 2], us[std::min(us.size() - 1, us.size() * 99 / 100)]};
}

/// `klimt serve` on a free port, stopped with SIGTERM at the end.
struct ServeProcess {
  pid_t pid = -1;
  std::string address;
  std::filesystem::path dir;
  ServeProcess() {
    dir = std::filesystem::temp_directory_path() / ("klimt-bench-server-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    const std::string port_file = (dir / "port").string();
    std::vector<std::string> args = {KLIMT_CLI, "serve", "--listen", "127.0.0.1:0", "--port-file", port_file,
                                     "--data", std::string(KLIMT_SOURCE_DIR) + "/assets", "--max-worlds", "64"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) throw std::runtime_error("cannot start klimt serve");
    int port = 0;
    for (int i = 0; i < 3000 && port == 0; ++i) {
      std::ifstream in(port_file);
      if (!(in >> port)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (port == 0) throw std::runtime_error("klimt serve did not start");
    address = "127.0.0.1:" + std::to_string(port);
  }
  ~ServeProcess() {
    kill(pid, SIGTERM);
    waitpid(pid, nullptr, 0);
    std::filesystem::remove_all(dir);
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string address;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--address") && i + 1 < argc) address = argv[++i];
    else if (!std::strcmp(argv[i], "--json")) json = true;
    else {
      std::fprintf(stderr, "usage: bench_server [--address HOST:PORT] [--json]\n");
      return 2;
    }
  }
  std::unique_ptr<ServeProcess> own;
  if (address.empty()) {
    own = std::make_unique<ServeProcess>();
    address = own->address;
  }
  klimt::Client client(address);
  const klimt::RemoteModel arm = client.load_model(kArm);
  const klimt::RemoteWorld world = client.create_world(arm);
  const Eigen::VectorXd hold = arm.q_initial;

  // Round trips.
  const Latency get_state = measure(2000, [&] { client.get_state(world); });
  const Latency step1 = measure(2000, [&] { client.step_to(world, 1, hold); });

  // Steps per second: step(100) over the wire against the same loop here (controller + step).
  const int calls = 100;
  auto t0 = Clock::now();
  for (int i = 0; i < calls; ++i) client.step_to(world, 100, hold);
  const double wire_steps = calls * 100 / seconds(t0, Clock::now());
  const klimt::Model m = klimt::compile(klimt::load_robot(std::string(KLIMT_SOURCE_DIR) + "/assets/" + kArm));
  klimt::sim::World local(m);
  local.set_state(m.q_initial, Eigen::VectorXd::Zero(m.nv));
  klimt::sim::Controller controller(m, klimt::sim::ControllerOptions{});
  Eigen::VectorXd tau(m.nv), zero = Eigen::VectorXd::Zero(m.nv);
  Eigen::VectorXi sat(m.nv);
  t0 = Clock::now();
  for (int i = 0; i < calls * 100; ++i) {
    controller.compute(local.q(), local.v(), m.q_initial, zero, zero, tau, sat);
    local.set_torque(tau);
    local.step();
  }
  const double local_steps = calls * 100 / seconds(t0, Clock::now());

  // 640x480 frames per second.
  klimt::RenderSettings rs;
  rs.width = 640;
  rs.height = 480;
  const int frames = 30;
  client.render(world, rs);  // the server's renderer for this size is made once
  t0 = Clock::now();
  for (int i = 0; i < frames; ++i) client.render(world, rs);
  const double fps_rgb = frames / seconds(t0, Clock::now());
  rs.png = true;
  t0 = Clock::now();
  for (int i = 0; i < frames; ++i) client.render_bytes(world, rs);
  const double fps_png = frames / seconds(t0, Clock::now());
  klimt::Data d(m);
  klimt::fk(m, d, m.q_initial);
  const klimt::render::Frame frame = klimt::render::build_frame(m, d);
  klimt::render::Renderer renderer(640, 480);
  const klimt::render::Camera camera = klimt::render::auto_frame(frame, 640.0 / 480);
  renderer.render(frame, camera);
  t0 = Clock::now();
  for (int i = 0; i < frames; ++i) {
    klimt::Data dd(m);
    klimt::fk(m, dd, m.q_initial);
    renderer.render(klimt::render::build_frame(m, dd), camera);
  }
  const double fps_local = frames / seconds(t0, Clock::now());

  // Throughput: N clients, each stepping its own world with step(1) calls for 2 s.
  struct Throughput {
    int clients = 0;
    double calls_per_s = 0;
  };
  std::vector<Throughput> throughput;
  for (int n : {1, 4, 16}) {
    std::vector<long> done(static_cast<std::size_t>(n), 0);
    std::vector<std::thread> threads;
    const auto start = Clock::now() + std::chrono::milliseconds(300);
    const auto stop = start + std::chrono::seconds(2);
    for (int c = 0; c < n; ++c)
      threads.emplace_back([&, c] {
        klimt::Client mine(address);
        const klimt::RemoteWorld w = mine.create_world(arm);
        std::this_thread::sleep_until(start);
        long k = 0;
        while (Clock::now() < stop) {
          mine.step_to(w, 1, hold);
          ++k;
        }
        done[static_cast<std::size_t>(c)] = k;
        mine.close_world(w);
      });
    for (auto& t : threads) t.join();
    long total = 0;
    for (long k : done) total += k;
    throughput.push_back({n, total / 2.0});
  }

  if (json) {
    std::printf("{\"get_state_us\": {\"median\": %.1f, \"p99\": %.1f}, \"step1_us\": {\"median\": %.1f, \"p99\": %.1f},\n",
                get_state.median_us, get_state.p99_us, step1.median_us, step1.p99_us);
    std::printf(" \"steps_per_s\": {\"wire_step100\": %.0f, \"in_process\": %.0f},\n", wire_steps, local_steps);
    std::printf(" \"frames_per_s_640x480\": {\"wire_rgb\": %.1f, \"wire_png\": %.1f, \"in_process\": %.1f},\n", fps_rgb,
                fps_png, fps_local);
    std::printf(" \"step1_calls_per_s\": {");
    for (size_t i = 0; i < throughput.size(); ++i)
      std::printf("%s\"%d\": %.0f", i ? ", " : "", throughput[i].clients, throughput[i].calls_per_s);
    std::printf("}}\n");
    return 0;
  }
  std::printf("klimt serve, C++ client, %s, industrial6 (6 joints), %u cores\n", address.c_str(),
              std::thread::hardware_concurrency());
  std::printf("  get_state round trip           median %8.1f us   p99 %8.1f us\n", get_state.median_us, get_state.p99_us);
  std::printf("  step(1) round trip             median %8.1f us   p99 %8.1f us\n", step1.median_us, step1.p99_us);
  std::printf("  steps/s, step(100) calls       %10.0f   in process %10.0f   (%.0f %%)\n", wire_steps, local_steps,
              100 * wire_steps / local_steps);
  std::printf("  640x480 frames/s               RGB %6.1f   PNG %6.1f   in process %6.1f\n", fps_rgb, fps_png, fps_local);
  for (const Throughput& t : throughput)
    std::printf("  step(1) calls/s, %2d clients    %10.0f\n", t.clients, t.calls_per_s);
  return 0;
}
