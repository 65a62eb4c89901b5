// The run of a scene: assemble, plan, build the world, step the simulation along the plan,
// render a frame every 1/fps of simulated time on a second thread (OSMesa and the encoder work
// while the simulation goes on), then write the report, the CSV and the plots, all into a
// temporary folder that replaces the output folder only when everything succeeded.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <future>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "klimt/dynamics.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/render.hpp"
#include "run/internal.hpp"

namespace klimt {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The output folder, written as a temporary folder beside it and moved into place by commit().
// Destroyed without commit() it removes everything it made.
class OutputFolder {
 public:
  explicit OutputFolder(const fs::path& final_path) : final_(final_path) {
    const fs::path parent = final_.has_parent_path() ? final_.parent_path() : fs::path(".");
    if (!fs::exists(parent)) {
      // Remember the first folder made, so that a failed run takes it away again.
      for (fs::path p = parent; !p.empty() && !fs::exists(p); p = p.parent_path()) made_parent_ = p;
      fs::create_directories(parent);
    }
    tmp_ = parent / ("." + final_.filename().string() + ".tmp-" + std::to_string(::getpid()));
    fs::remove_all(tmp_);
    fs::create_directories(tmp_);
  }
  ~OutputFolder() {
    if (committed_) return;
    std::error_code ec;
    fs::remove_all(tmp_, ec);
    if (!made_parent_.empty()) fs::remove_all(made_parent_, ec);
  }
  const fs::path& path() const { return tmp_; }
  void commit() {
    const fs::path old = final_.string() + ".old-" + std::to_string(::getpid());
    std::error_code ec;
    if (fs::exists(final_)) fs::rename(final_, old);
    fs::rename(tmp_, final_);
    fs::remove_all(old, ec);
    committed_ = true;
  }

 private:
  fs::path final_, tmp_, made_parent_;
  bool committed_ = false;
};

// A bounded queue between two threads; close() ends it (pop() then returns false once empty).
template <class T>
class Channel {
 public:
  explicit Channel(size_t capacity) : capacity_(capacity) {}
  /// False when the channel was closed (the item is dropped).
  bool push(T item) {
    std::unique_lock<std::mutex> lock(mutex_);
    room_.wait(lock, [&] { return items_.size() < capacity_ || closed_; });
    if (closed_) return false;
    items_.push_back(std::move(item));
    ready_.notify_one();
    return true;
  }
  /// Queues an item when there is room, without waiting; false (the item is dropped) otherwise.
  bool try_push(T item) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_ || items_.size() >= capacity_) return false;
    items_.push_back(std::move(item));
    ready_.notify_one();
    return true;
  }
  /// Takes an item when one is queued, without waiting.
  bool try_pop(T& item) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (items_.empty()) return false;
    item = std::move(items_.front());
    items_.pop_front();
    room_.notify_one();
    return true;
  }
  bool pop(T& item) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [&] { return !items_.empty() || closed_; });
    if (items_.empty()) return false;
    item = std::move(items_.front());
    items_.pop_front();
    room_.notify_one();
    return true;
  }
  /// Ends the channel; `drop`: forget what is still queued.
  void close(bool drop) {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    if (drop) items_.clear();
    ready_.notify_all();
    room_.notify_all();
  }

 private:
  size_t capacity_;
  std::mutex mutex_;
  std::condition_variable ready_, room_;
  std::deque<T> items_;
  bool closed_ = false;
};

// Rendering and encoding on threads of their own, fed with snapshots of the poses: the
// simulation, llvmpipe and the encoder work at the same time. llvmpipe waits for its own
// rasterizer threads at the end of every frame, so one renderer keeps about one core busy; two
// renderers (one OSMesa context each) render alternate frames, and the encoder puts them back
// in order.
class FramePipeline {
 public:
  struct Snapshot {
    int index = 0;
    double t = 0;
    std::vector<Eigen::Isometry3d> X_WB, objects;
    std::vector<render::Contact> contacts;
    std::string caption;
  };
  struct Setup {
    const Model* model = nullptr;
    render::Frame frame;
    std::vector<int> object_items;  ///< frame item of each scene object
    std::vector<Eigen::Isometry3d> object_X_OG;  ///< geometry in its object
    render::Camera camera;
    render::RenderOptions render;
    int width = 0, height = 0;
    double fps = 30;
    int renderers = 1;
    std::vector<std::string> paths;  ///< video.mp4, video.gif, frames/frame_%05d.png
  };

  explicit FramePipeline(Setup setup) : setup_(std::move(setup)) {
    render::VideoOptions vo;
    vo.fps = setup_.fps;
    vo.preset = "ultrafast";  // x264: the encoder shares the cores with llvmpipe and the simulation
    for (const std::string& p : setup_.paths) writers_.emplace_back(p, setup_.width, setup_.height, vo);
    for (int k = 0; k < setup_.renderers; ++k) {
      std::promise<void> ready;
      std::future<void> started = ready.get_future();
      render_threads_.emplace_back([this, p = std::move(ready)]() mutable { render_loop(p); });
      try {
        started.get();  // throws when the renderer cannot start
      } catch (...) {
        stop(false);
        throw;
      }
    }
    encode_thread_ = std::thread([this] { encode_loop(); });
  }
  ~FramePipeline() { stop(false); }

  void push(Snapshot s) {
    rethrow();
    snapshots_.push(std::move(s));
  }

  /// Waits for every frame and finishes the files; returns the frames written.
  int finish() {
    stop(true);
    rethrow();
    for (render::VideoWriter& w : writers_) w.finish();
    return frames_;
  }

 private:
  struct Rendered {
    int index = 0;
    render::Image image;
  };

  void rethrow() {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (error_) std::rethrow_exception(error_);
  }
  void fail() {
    {
      std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
    snapshots_.close(true);
    images_.close(true);
    spare_.close(true);
  }
  // `keep`: render and encode what is queued; otherwise drop it (the writers, never finished,
  // leave nothing behind).
  void stop(bool keep) {
    snapshots_.close(!keep);
    for (std::thread& t : render_threads_)
      if (t.joinable()) t.join();
    images_.close(!keep);
    if (encode_thread_.joinable()) encode_thread_.join();
    spare_.close(true);
  }

  void render_loop(std::promise<void>& ready) {
    std::optional<render::Renderer> renderer;
    try {
      renderer.emplace(setup_.width, setup_.height, setup_.render);
      ready.set_value();
    } catch (...) {
      ready.set_exception(std::current_exception());
      return;
    }
    try {
      const Model& m = *setup_.model;
      Data d(m);
      render::Frame frame = setup_.frame;  // each renderer moves its own copy
      const int scale = std::max(1, setup_.height / 360);
      Snapshot s;
      while (snapshots_.pop(s)) {
        d.X_WB = s.X_WB;
        for (size_t f = 0; f < m.frames.size(); ++f)
          d.X_WF[f] = m.frames[f].body >= 0 ? s.X_WB[m.frames[f].body] * m.frames[f].X_BF : m.frames[f].X_BF;
        render::update_poses(frame, m, d);
        for (size_t o = 0; o < setup_.object_items.size(); ++o)
          frame.items[setup_.object_items[o]].X_WG = s.objects[o] * setup_.object_X_OG[o];
        frame.contacts = s.contacts;
        Rendered r;
        r.index = s.index;
        spare_.try_pop(r.image);  // an image the encoder is done with: no new buffer
        renderer->render(frame, setup_.camera, r.image);
        render::draw_text(r.image, 4 * scale, 4 * scale, s.caption, scale);
        if (!images_.push(std::move(r))) break;
      }
    } catch (...) {
      fail();
    }
  }

  void encode_loop() {
    try {
      std::map<int, render::Image> waiting;  // frames that came before their turn
      Rendered r;
      while (images_.pop(r)) {
        waiting.emplace(r.index, std::move(r.image));
        for (auto it = waiting.find(frames_); it != waiting.end(); it = waiting.find(frames_)) {
          for (render::VideoWriter& w : writers_) w.add(it->second);
          ++frames_;
          render::Image done = std::move(it->second);
          waiting.erase(it);
          // Never waits: once the renderers have stopped taking buffers back, a full channel
          // would block the encoder for good (the run hung at its end about one time in ten).
          spare_.try_push(std::move(done));
        }
      }
      if (!waiting.empty()) throw Error("video: frames missing from the renderers");
    } catch (...) {
      fail();
    }
  }

  Setup setup_;
  std::vector<render::VideoWriter> writers_;
  Channel<Snapshot> snapshots_{4};
  Channel<Rendered> images_{4};
  Channel<render::Image> spare_{8};
  std::vector<std::thread> render_threads_;
  std::thread encode_thread_;
  std::mutex error_mutex_;
  std::exception_ptr error_;
  int frames_ = 0;
};

// The controller's gains: the defaults of sim.hpp, replaced per joint where the scene says.
sim::ControllerOptions controller_options(const Scene& scene, const Assembly& a) {
  const SceneSimulation& s = scene.simulation;
  sim::ControllerOptions c;
  c.kind = s.controller;
  c.omega = s.omega;
  c.zeta = s.zeta;
  if (s.gains.empty() || c.kind == sim::ControllerKind::Passive) return c;
  const Model& m = a.model;
  if (c.kind == sim::ControllerKind::ComputedTorque) {
    c.kp = Eigen::VectorXd::Constant(m.nv, c.omega * c.omega);
    c.kd = Eigen::VectorXd::Constant(m.nv, 2 * c.zeta * c.omega);
  } else {
    Data d(m);
    Eigen::MatrixXd M(m.nv, m.nv);
    crba(m, d, a.q_start, M);
    c.kp = M.diagonal() * c.omega * c.omega;
    c.kd = M.diagonal() * 2 * c.zeta * c.omega;
  }
  for (const SceneSimulation::Gain& g : s.gains) {
    const AssembledRobot* r = g.robot.empty() ? &a.robots.front() : a.find(g.robot);
    MotionSpec spec;
    spec.motion.kind = Motion::Kind::Ptp;
    spec.joints.push_back({g.joint, 0, g.where});
    const Motion mo = resolve_motion(spec, m, r->scope);
    const int iq = mo.joints.front().first;
    if (g.kp) c.kp[iq] = *g.kp;
    if (g.kd) c.kd[iq] = *g.kd;
  }
  return c;
}

render::Contact contact_arrow(const sim::Contact& c) { return {c.point, c.normal * c.normal_force}; }

std::string caption(const ScenePlan& plan, double t) {
  const int e = run::entry_at(plan, t);
  std::string what = "settling";
  if (e >= 0 && t <= plan.duration) {
    const ScenePlan::Entry& en = plan.entries[e];
    what = "#" + std::to_string(e + 1) + " " + en.kind + (en.robot.empty() ? "" : " " + en.robot);
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "t = %6.2f s  ", t);
  return buf + what;
}

}  // namespace

RunResult run_scene(const Scene& scene, const RunOptions& options) {
  const Clock::time_point wall0 = Clock::now();
  const SceneOutput& so = scene.output;
  const bool video = options.video.value_or(so.video), gif = options.gif.value_or(so.gif),
             frames = options.frames.value_or(so.frames), plots = options.plots.value_or(so.plots);
  const int width = options.width.value_or(so.width), height = options.height.value_or(so.height);
  const double fps = options.fps.value_or(so.fps);
  if (width < 16 || height < 16 || width > 7680 || height > 4320) throw Error("the image size must lie between 16 x 16 and 7680 x 4320 pixels");
  if (!(fps > 0) || fps > 240) throw Error("fps must lie in (0, 240]");

  // Everything that can fail on the input fails here, before any output exists.
  const Assembly assembly = assemble(scene, options.load);
  const Model& m = assembly.model;
  const ScenePlan plan = plan_scene(scene, assembly);
  const std::vector<Eigen::Isometry3d> object_poses = object_start_poses(scene, assembly);

  const SceneSimulation& ss = scene.simulation;
  sim::World world(m, ss.world);
  world.set_state(plan.q_start, Eigen::VectorXd::Zero(m.nv));
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    sim::ObjectSpec spec = scene.objects[o].spec;
    spec.pose = object_poses[o];
    try {
      world.add_object(spec);
    } catch (const Error& e) {
      throw Error(scene.objects[o].where + ": " + e.what());
    }
  }
  sim::SimulationOptions sim_options;
  sim_options.record_rate = ss.record_rate;
  sim_options.controller = controller_options(scene, assembly);
  sim::Simulation simulation(world, sim_options);
  if (plan.has_trajectory) simulation.follow(&plan.trajectory);
  else simulation.follow(&plan.input);

  const fs::path final_dir = options.output_dir.empty() ? fs::path("out") / scene.name : fs::path(options.output_dir);
  OutputFolder out(final_dir);
  run::RunData data;
  data.scene = &scene;
  data.assembly = &assembly;
  data.plan = &plan;
  data.dt = ss.world.dt;

  // The picture: the robot at the start, the objects, the planned TCP path.
  std::unique_ptr<FramePipeline> pipeline;
  const bool pictures = video || gif || frames;
  if (pictures) {
    FramePipeline::Setup setup;
    setup.model = &m;
    Data d(m);
    fk(m, d, plan.q_start);
    setup.frame = render::build_frame(m, d);
    setup.frame.ground.z = ss.world.ground_height;
    setup.frame.ground.visible = ss.world.ground;
    for (size_t o = 0; o < scene.objects.size(); ++o) {
      Geometry g = scene.objects[o].spec.geometry;
      g.origin = Origin{};
      render::Item& item = setup.frame.add_geometry(g, object_poses[o], scene.objects[o].color);
      item.name = scene.objects[o].spec.name;
      setup.object_items.push_back(static_cast<int>(setup.frame.items.size()) - 1);
      setup.object_X_OG.push_back(object_poses[o].inverse() * item.X_WG);
    }
    for (const AssembledRobot& r : assembly.robots) {
      if (!r.host.empty() || !r.tcp.valid() || !plan.has_trajectory) continue;
      std::vector<Eigen::Vector3d> path;
      Eigen::VectorXd q(m.nq), v(m.nq), acc(m.nq);
      for (double t = 0; t <= plan.duration + 1e-9; t += 0.02) {
        plan.sample(t, q, v, acc);
        fk(m, d, q);
        path.push_back(frame_pose(d, r.tcp).translation());
      }
      if (path.size() > 1) setup.frame.add_trail(std::move(path), Eigen::Vector4d(0.1, 0.45, 0.9, 0.8));
    }
    const double aspect = static_cast<double>(width) / height;
    const SceneCamera& c = scene.camera;
    setup.camera = c.given ? render::Camera::look_at(c.position, c.target, c.up, c.fov_deg) : render::auto_frame(setup.frame, aspect);
    setup.width = width;
    setup.height = height;
    setup.render.fxaa = so.antialias == "fxaa";
    setup.render.samples = so.antialias == "msaa4" ? 4 : so.antialias == "msaa2" ? 2 : 1;
    if (!so.shadows) setup.render.shadow_map = -1;
    setup.fps = fps;
    setup.renderers = std::thread::hardware_concurrency() >= 2 ? 2 : 1;
    if (video) setup.paths.push_back((out.path() / "video.mp4").string());
    if (gif) setup.paths.push_back((out.path() / "video.gif").string());
    if (frames) {
      fs::create_directories(out.path() / "frames");
      setup.paths.push_back((out.path() / "frames" / "frame_%05d.png").string());
    }
    pipeline = std::make_unique<FramePipeline>(std::move(setup));
  }

  // The loop.
  const double dt = ss.world.dt;
  const double total = plan.duration + ss.settle;
  const long nsteps = std::max(1L, std::lround(total / dt));
  data.duration = nsteps * dt;
  const int nframes = pictures ? static_cast<int>(std::floor(data.duration * fps + 1e-9)) + 1 : 0;
  int frame = 0;
  size_t next_event = 0;
  data.entry_wall.assign(plan.entries.size(), 0.0);
  auto snapshot = [&]() {
    FramePipeline::Snapshot s;
    s.index = frame;
    s.t = world.time();
    for (int b = 0; b < static_cast<int>(m.bodies.size()); ++b) s.X_WB.push_back(world.body_pose(b));
    for (int o = 0; o < world.object_count(); ++o) s.objects.push_back(world.object_pose(o));
    for (const sim::Contact& c : world.contacts()) s.contacts.push_back(contact_arrow(c));
    s.caption = caption(plan, s.t);
    pipeline->push(std::move(s));
    ++frame;
  };
  auto sample_objects = [&]() {
    std::vector<Eigen::Vector3d> p;
    for (int o = 0; o < world.object_count(); ++o) p.push_back(world.object_pose(o).translation());
    data.object_positions.push_back(std::move(p));
  };
  for (int o = 0; o < world.object_count(); ++o) data.object_start.push_back(world.object_pose(o));
  sample_objects();  // the sample the simulation recorded at its construction
  Clock::time_point last = Clock::now(), last_progress = last;
  for (long k = 0; k < nsteps; ++k) {
    const double t = world.time();
    for (; next_event < plan.events.size() && plan.events[next_event].t <= t + 0.5 * dt; ++next_event) {
      const ScenePlan::Event& e = plan.events[next_event];
      try {
        if (e.attach) world.attach(e.object, e.frame);
        else if (world.attached(e.object)) world.detach(e.object);
      } catch (const Error& err) {
        throw Error(plan.entries[e.entry].label + ": " + err.what());
      }
    }
    while (frame < nframes && frame / fps <= t + 0.5 * dt) snapshot();
    const size_t recorded = simulation.recording().t.size();
    try {
      simulation.step();
    } catch (const sim::DivergenceError& e) {
      const int en = run::entry_at(plan, e.time);
      throw Error((en >= 0 && e.time <= plan.duration ? plan.entries[en].label : scene.source + ": settling after the program") +
                  ": the run diverged " + run::at_time(e.time) + " (step " + std::to_string(e.step) + "), body '" + e.body +
                  "': " + e.what());
    }
    if (simulation.recording().t.size() > recorded) sample_objects();
    const Clock::time_point now = Clock::now();
    const double spent = std::chrono::duration<double>(now - last).count();
    last = now;
    const int en = run::entry_at(plan, t);
    if (en >= 0 && t < plan.duration) data.entry_wall[en] += spent;
    else data.settle_wall += spent;
    if (options.progress && std::chrono::duration<double>(now - last_progress).count() > 0.1) {
      last_progress = now;
      options.progress({world.time(), data.duration, seconds_since(wall0), frame});
    }
  }
  while (frame < nframes) snapshot();
  if (pipeline) {
    const Clock::time_point t0 = Clock::now();
    data.frames = pipeline->finish();
    data.settle_wall += seconds_since(t0);  // the encoder's tail
  }
  if (options.progress) options.progress({world.time(), data.duration, seconds_since(wall0), frame});

  data.recording = simulation.recording();
  data.summary = simulation.summary();
  data.steps = nsteps;
  for (int o = 0; o < world.object_count(); ++o) data.object_end.push_back(world.object_pose(o));
  data.video = pictures;
  data.width = width;
  data.height = height;
  data.fps = fps;
  if (video) data.files.push_back("video.mp4");
  if (gif) data.files.push_back("video.gif");
  if (frames) data.files.push_back("frames/");

  // The files.
  run::planned_at_samples(data);
  write_file_atomically((out.path() / "trajectory.csv").string(), run::trajectory_csv(data));
  data.files.push_back("trajectory.csv");
  if (plots)
    for (const std::string& f : run::write_plots(data, out.path().string(), 1200, 800)) data.files.push_back(f);
  data.files.push_back("report.json");
  data.wall_time = seconds_since(wall0);
  RunResult result;
  result.report_json = run::report_json(data);
  write_file_atomically((out.path() / "report.json").string(), result.report_json);
  out.commit();
  result.output_dir = final_dir.string();
  result.duration = data.duration;
  result.wall_time = data.wall_time;
  result.real_time_factor = data.wall_time > 0 ? data.duration / data.wall_time : 0;
  result.video_frames = data.frames;
  result.files = data.files;
  return result;
}

}  // namespace klimt
