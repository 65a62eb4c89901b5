// The loop of a run: the simulation stepped over the program and the settling time, with the
// program's attach/detach events at their instants, a snapshot for the pictures every 1/fps of
// simulated time, object positions at every recorded sample and wall time per program entry.
#include <cmath>
#include <cstdio>

#include "klimt/error.hpp"
#include "run/stages.hpp"

namespace klimt::run {

namespace {

render::Contact contact_arrow(const sim::Contact& c) { return {c.point, c.normal * c.normal_force}; }

std::string caption(const ScenePlan& plan, double t) {
  const int e = entry_at(plan, t);
  std::string what = "settling";
  if (e >= 0 && t <= plan.duration) {
    const ScenePlan::Entry& en = plan.entries[e];
    what = "#" + std::to_string(e + 1) + " " + en.kind + (en.robot.empty() ? "" : " " + en.robot);
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "t = %6.2f s  ", t);
  return buf + what;
}

// One run's loop state; step_and_record below is its recipe.
class Recorder {
 public:
  Recorder(const Scene& scene, const ScenePlan& plan, SimulationSetup& sim, FramePipeline* pictures, double fps)
      : scene_(scene), plan_(plan), world_(*sim.world), simulation_(*sim.simulation), pictures_(pictures), fps_(fps) {}

  // Attach and detach events due at time t.
  void fire_events(double t, double dt) {
    for (; next_event_ < plan_.events.size() && plan_.events[next_event_].t <= t + 0.5 * dt; ++next_event_) {
      const ScenePlan::Event& e = plan_.events[next_event_];
      try {
        if (e.attach) world_.attach(e.object, e.frame);
        else if (world_.attached(e.object)) world_.detach(e.object);
      } catch (const Error& err) {
        throw Error(plan_.entries[e.entry].label + ": " + err.what());
      }
    }
  }

  // The video frames due by time t (all that are left when `nframes` is reached last).
  void snapshots_until(double t, double dt, int nframes) {
    while (frame_ < nframes && frame_ / fps_ <= t + 0.5 * dt) snapshot();
  }
  void remaining_snapshots(int nframes) {
    while (frame_ < nframes) snapshot();
  }

  // One step; a divergence names the program entry (or the settling), the time, the step and the body.
  void step() {
    try {
      simulation_.step();
    } catch (const sim::DivergenceError& e) {
      const int en = entry_at(plan_, e.time);
      throw Error((en >= 0 && e.time <= plan_.duration ? plan_.entries[en].label : scene_.source + ": settling after the program") +
                  ": the run diverged " + at_time(e.time) + " (step " + std::to_string(e.step) + "), body '" + e.body +
                  "': " + e.what());
    }
  }

  void sample_objects(RunData& data) const {
    std::vector<Eigen::Vector3d> p;
    for (int o = 0; o < world_.object_count(); ++o) p.push_back(world_.object_pose(o).translation());
    data.object_positions.push_back(std::move(p));
  }

  int frames() const { return frame_; }

  // The pose samples due by time t (for the key frames and the replay).
  void poses_until(double t, double dt, double rate, RunData& data) const {
    while (static_cast<double>(data.poses.size()) / rate <= t + 0.5 * dt) {
      data.poses.push_back(state());
      data.poses.back().index = static_cast<int>(data.poses.size()) - 1;
    }
  }
  void last_pose(RunData& data) const {
    if (!data.poses.empty() && data.poses.back().t >= world_.time() - 1e-12) return;
    data.poses.push_back(state());
    data.poses.back().index = static_cast<int>(data.poses.size()) - 1;
  }

 private:
  // The bodies, objects and contacts now, and the caption.
  FramePipeline::Snapshot state() const {
    FramePipeline::Snapshot s;
    s.t = world_.time();
    const int nb = static_cast<int>(world_.model().bodies.size());
    for (int b = 0; b < nb; ++b) s.X_WB.push_back(world_.body_pose(b));
    for (int o = 0; o < world_.object_count(); ++o) s.objects.push_back(world_.object_pose(o));
    for (const sim::Contact& c : world_.contacts()) s.contacts.push_back(contact_arrow(c));
    s.caption = caption(plan_, s.t);
    return s;
  }

  void snapshot() {
    FramePipeline::Snapshot s = state();
    s.index = frame_;
    pictures_->push(std::move(s));
    ++frame_;
  }

  const Scene& scene_;
  const ScenePlan& plan_;
  sim::World& world_;
  sim::Simulation& simulation_;
  FramePipeline* pictures_;
  double fps_;
  int frame_ = 0;
  size_t next_event_ = 0;
};

// Everything written names the joints as Assembly::joint_labels does (ROBOT.JOINT in a cell);
// the simulation knows them by the model's names.
void label_joints(RunData& data) {
  const Model& m = data.assembly->model;
  const std::vector<std::string>& labels = data.assembly->joint_labels;
  auto label = [&](std::string& name) {
    const int j = m.joint_index(name);
    if (j >= 0) name = labels[j];
  };
  for (std::string& name : data.recording.joints) label(name);
  for (sim::Recording::Saturation& s : data.recording.saturations) label(s.joint);
  for (std::string& name : data.summary.joints) label(name);
  // The base columns follow the joints: ROBOT.base.x in a scene of several robots, base.x alone.
  if (data.assembly->robots.size() < 2) return;
  for (sim::Recording::Base& b : data.recording.bases)
    for (const AssembledRobot& r : data.assembly->robots)
      if (r.floating == b.joint) b.label = r.name;
}

}  // namespace

RunData step_and_record(const Scene& scene, const Assembly& assembly, const ScenePlan& plan, SimulationSetup& sim,
                        FramePipeline* pictures, const Settings& settings,
                        const std::function<void(const RunProgress&)>& progress, Clock::time_point wall0,
                        const std::function<std::string()>& stop) {
  sim::World& world = *sim.world;
  sim::Simulation& simulation = *sim.simulation;
  RunData data;
  data.scene = &scene;
  data.assembly = &assembly;
  data.plan = &plan;
  const double dt = scene.simulation.world.dt;
  data.dt = dt;
  const long nsteps = std::max(1L, std::lround((plan.duration + scene.simulation.settle) / dt));
  data.duration = nsteps * dt;
  const int nframes = pictures ? static_cast<int>(std::floor(data.duration * settings.fps + 1e-9)) + 1 : 0;
  data.entry_wall.assign(plan.entries.size(), 0.0);

  Recorder rec(scene, plan, sim, pictures, settings.fps);
  const bool track = settings.keyframes || settings.replay;
  for (int o = 0; o < world.object_count(); ++o) data.object_start.push_back(world.object_pose(o));
  rec.sample_objects(data);  // the sample the simulation recorded at its construction
  Clock::time_point last = Clock::now(), last_progress = last;
  for (long k = 0; k < nsteps; ++k) {
    const double t = world.time();
    if (stop) {
      // Asked every step: an interrupt must end the run within a second of the signal.
      const std::string reason = stop();
      if (!reason.empty())
        throw Error(scene.source + ": " + reason + " at t = " + format_number(std::round(t * 1000) / 1000) + " s of " +
                    format_number(std::round(data.duration * 1000) / 1000) + " s; nothing was written");
    }
    rec.fire_events(t, dt);
    rec.snapshots_until(t, dt, nframes);
    if (track) rec.poses_until(t, dt, data.pose_rate, data);
    const size_t recorded = simulation.recording().t.size();
    rec.step();
    if (simulation.recording().t.size() > recorded) rec.sample_objects(data);
    // Wall time goes to the entry that ran this step, or to the settling.
    const Clock::time_point now = Clock::now();
    const double spent = std::chrono::duration<double>(now - last).count();
    last = now;
    const int en = entry_at(plan, t);
    if (en >= 0 && t < plan.duration) data.entry_wall[en] += spent;
    else data.settle_wall += spent;
    if (progress && std::chrono::duration<double>(now - last_progress).count() > 0.1) {
      last_progress = now;
      progress({world.time(), data.duration, seconds_since(wall0), rec.frames()});
    }
  }
  rec.remaining_snapshots(nframes);
  if (track) rec.last_pose(data);

  data.recording = simulation.recording();
  data.summary = simulation.summary();
  label_joints(data);
  data.steps = nsteps;
  for (int o = 0; o < world.object_count(); ++o) data.object_end.push_back(world.object_pose(o));
  data.video = settings.pictures();
  data.width = settings.width;
  data.height = settings.height;
  data.fps = settings.fps;
  return data;
}

void finish_pictures(FramePipeline* pictures, RunData& data, const std::function<void(const RunProgress&)>& progress,
                     Clock::time_point wall0) {
  if (pictures) {
    const Clock::time_point t0 = Clock::now();
    data.frames = pictures->finish();
    data.settle_wall += seconds_since(t0);  // the renderers' and the encoder's tail
  }
  if (progress) progress({data.duration, data.duration, seconds_since(wall0), data.frames});
}

}  // namespace klimt::run
