// The pictures of a run: the scene as a render::Frame at the start (the robot, the objects, the
// planned TCP paths), its camera and quality, and the frame pipeline that renders and encodes it;
// and the key frames, a few small pictures rendered through the same pipeline from the run's
// pose samples after the loop.
#include <algorithm>
#include <cmath>
#include <thread>

#include "klimt/kinematics.hpp"
#include "run/stages.hpp"

namespace klimt::run {

namespace fs = std::filesystem;

// The robot at the start, the objects, and the planned path of every root robot's TCP.
void build_picture(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                   const std::vector<Eigen::Isometry3d>& object_poses, FramePipeline::Setup& setup) {
  const Model& m = assembly.model;
  const sim::WorldOptions& w = scene.simulation.world;
  setup.model = &m;
  Data d(m);
  fk(m, d, plan.q_start);
  setup.frame = render::build_frame(m, d);
  setup.frame.ground.z = w.ground_height;
  setup.frame.ground.visible = w.ground;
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
}

namespace {

// The camera, the size, the quality, and the files to write.
void picture_settings(const Scene& scene, const Settings& settings, const fs::path& dir, FramePipeline::Setup& setup) {
  const SceneOutput& so = scene.output;
  const double aspect = static_cast<double>(settings.width) / settings.height;
  const SceneCamera& c = scene.camera;
  setup.camera = c.given ? render::Camera::look_at(c.position, c.target, c.up, c.fov_deg) : render::auto_frame(setup.frame, aspect);
  setup.width = settings.width;
  setup.height = settings.height;
  setup.render.fxaa = so.antialias == "fxaa";
  setup.render.samples = so.antialias == "msaa4" ? 4 : so.antialias == "msaa2" ? 2 : 1;
  if (!so.shadows) setup.render.shadow_map = -1;
  setup.fps = settings.fps;
  setup.renderers = std::thread::hardware_concurrency() >= 2 ? 2 : 1;
  if (settings.video) setup.paths.push_back((dir / "video.mp4").string());
  if (settings.gif) setup.paths.push_back((dir / "video.gif").string());
  if (settings.frames) {
    fs::create_directories(dir / "frames");
    setup.paths.push_back((dir / "frames" / "frame_%05d.png").string());
  }
}

// The instants of the key frames: the start, every attach (grasp close) and detach (open), the
// end; 4 to 6 of them (evenly spaced ones added when there are few events, events dropped
// evenly when there are many). Returned as indices into the pose samples, increasing.
std::vector<size_t> keyframe_samples(const ScenePlan& plan, const std::vector<FramePipeline::Snapshot>& poses) {
  constexpr size_t kMin = 4, kMax = 6;
  const double end = poses.back().t;
  std::vector<double> events;
  for (const ScenePlan::Event& e : plan.events)
    if (e.t > 0 && e.t < end) events.push_back(e.t);
  // Grips that grasp by contact are no events: their closing and opening count too.
  for (const ScenePlan::Grasp& g : plan.grasps)
    for (double t : {g.t_close, g.t_open})
      if (t > 0 && t < end && std::find(events.begin(), events.end(), t) == events.end()) events.push_back(t);
  std::sort(events.begin(), events.end());
  if (events.size() > kMax - 2) {
    std::vector<double> kept;
    for (size_t k = 0; k < kMax - 2; ++k) kept.push_back(events[k * (events.size() - 1) / (kMax - 3)]);
    events = kept;
  }
  std::vector<double> times{0.0};
  times.insert(times.end(), events.begin(), events.end());
  times.push_back(end);
  std::sort(times.begin(), times.end());
  // Too few: split the widest gaps.
  while (times.size() < kMin) {
    size_t widest = 1;
    for (size_t k = 2; k < times.size(); ++k)
      if (times[k] - times[k - 1] > times[widest] - times[widest - 1]) widest = k;
    times.insert(times.begin() + static_cast<long>(widest), 0.5 * (times[widest - 1] + times[widest]));
  }
  std::vector<size_t> picked;
  for (double t : times) {
    // The first sample at or after the instant (after a grasp closes: the object is held).
    size_t i = 0;
    while (i + 1 < poses.size() && poses[i].t < t - 1e-9) ++i;
    if (picked.empty() || picked.back() != i) picked.push_back(i);
  }
  return picked;
}

}  // namespace

std::vector<std::string> write_keyframes(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                                         const std::vector<Eigen::Isometry3d>& object_poses, const RunData& data,
                                         const fs::path& dir) {
  if (data.poses.empty()) return {};
  FramePipeline::Setup setup;
  build_picture(scene, assembly, plan, object_poses, setup);
  Settings small;
  small.width = kKeyframeWidth;
  small.height = kKeyframeHeight;
  small.video = false;
  picture_settings(scene, small, dir, setup);
  setup.renderers = 1;
  setup.render.shadow_map = scene.output.shadows ? 512 : -1;
  fs::create_directories(dir / "keyframes");
  setup.paths = {(dir / "keyframes" / "%02d.png").string()};
  std::vector<std::string> files;
  FramePipeline pipeline(std::move(setup));
  for (size_t i : keyframe_samples(plan, data.poses)) {
    FramePipeline::Snapshot s = data.poses[i];
    s.index = static_cast<int>(files.size());
    pipeline.push(std::move(s));
    files.push_back(render::sequence_path("keyframes/%02d.png", s.index));
  }
  pipeline.finish();
  return files;
}

std::unique_ptr<FramePipeline> start_pictures(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                                              const std::vector<Eigen::Isometry3d>& object_poses,
                                              const Settings& settings, const fs::path& dir) {
  if (!settings.pictures()) return nullptr;
  FramePipeline::Setup setup;
  build_picture(scene, assembly, plan, object_poses, setup);
  picture_settings(scene, settings, dir, setup);
  return std::make_unique<FramePipeline>(std::move(setup));
}

}  // namespace klimt::run
