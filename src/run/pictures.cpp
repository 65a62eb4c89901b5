// The pictures of a run: the scene as a render::Frame at the start (the robot, the objects, the
// planned TCP paths), its camera and quality, and the frame pipeline that renders and encodes it.
#include <thread>

#include "klimt/kinematics.hpp"
#include "run/stages.hpp"

namespace klimt::run {

namespace fs = std::filesystem;

namespace {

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

}  // namespace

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
