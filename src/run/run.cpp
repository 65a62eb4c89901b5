// The run of a scene as its recipe of stages (src/run/stages.hpp): settings, assembly, plan,
// simulation, pictures, the loop, key frames and replay, outputs. The outputs go into a temporary folder that replaces
// the output folder only when everything succeeded.
#include "run/output_folder.hpp"
#include "run/stages.hpp"

namespace klimt {
namespace {

// Between stages: a stop asked for while planning ends the run before anything is written.
void check_stop(const Scene& scene, const RunOptions& options, const char* stage) {
  if (!options.stop) return;
  const std::string reason = options.stop();
  if (!reason.empty()) throw Error(scene.source + ": " + reason + " (" + stage + "); nothing was written");
}

}  // namespace

RunResult run_scene(const Scene& scene, const RunOptions& options) {
  const run::Clock::time_point wall0 = run::Clock::now();
  const run::Settings settings = run::resolve_settings(scene, options);
  // Everything that can fail on the input fails here, before any output exists.
  const Assembly assembly = assemble(scene, options.load);
  check_stop(scene, options, "after assembling");
  const ScenePlan plan = plan_scene(scene, assembly);
  check_stop(scene, options, "after planning");
  const std::vector<Eigen::Isometry3d> object_poses = object_start_poses(scene, assembly);
  run::SimulationSetup sim = run::build_simulation(scene, assembly, plan, object_poses);

  run::OutputFolder out(settings.output_dir);
  std::unique_ptr<run::FramePipeline> pictures =
      run::start_pictures(scene, assembly, plan, object_poses, settings, out.path());
  run::RunData data = run::step_and_record(scene, assembly, plan, sim, pictures.get(), settings, options.progress, wall0,
                                               options.stop);
  check_stop(scene, options, "after the simulation");
  // From the poses sampled in the loop, after it: neither touches the simulation.
  if (settings.keyframes)
    for (const std::string& f : run::write_keyframes(scene, assembly, plan, object_poses, data, out.path())) data.files.push_back(f);
  if (settings.replay && run::write_replay(scene, assembly, plan, object_poses, data, out.path()) > 0) data.files.push_back("replay.glb");
  check_stop(scene, options, "before writing the outputs");
  // The key frames, the replay, the CSV and the plots are made while the video's renderers and
  // encoder still work through their queue (they need the recording, not the frames): on two
  // cores the tail of the video and these outputs overlap.
  run::write_data_files(data, settings, out.path());
  run::finish_pictures(pictures.get(), data, options.progress, wall0);
  RunResult result;
  result.report_json = run::write_report(data, out.path(), wall0);
  out.commit();

  result.output_dir = settings.output_dir.string();
  result.duration = data.duration;
  result.wall_time = data.wall_time;
  result.real_time_factor = data.wall_time > 0 ? data.duration / data.wall_time : 0;
  result.video_frames = data.frames;
  result.files = data.files;
  return result;
}

}  // namespace klimt
