// The stages of a scene run, each in a file of its own under src/run, called in order by
// run_scene (run.cpp) and by whatever else runs scenes (sweeps, response tests, the server):
//
//   resolve_settings   options.cpp      the scene's output section with the caller's overrides
//   assemble           assemble.cpp     load, mount, compile (scene.hpp)
//   plan_scene         plan_scene.cpp   the program planned and checked (scene.hpp)
//   build_simulation   simulation.cpp   the world at the start, the objects, the controller
//   start_pictures     pictures.cpp     the picture of the scene and its frame pipeline
//   step_and_record    record.cpp       the loop: events, steps, snapshots for the pictures
//   write_keyframes    pictures.cpp     keyframes/NN.png from the pose samples
//   write_replay       replay.cpp       replay.glb (animated glTF) from the pose samples
//   write_data_files   outputs.cpp      trajectory.csv, plots (while the pictures drain)
//   finish_pictures    record.cpp       the video's last frames rendered and encoded
//   write_report       outputs.cpp      report.json, report.html
//
// Everything that can fail on the input fails before the output folder exists.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "klimt/scene.hpp"
#include "klimt/sim.hpp"
#include "run/frame_pipeline.hpp"
#include "run/internal.hpp"

namespace klimt::run {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0);

/// What a run writes and how: the scene's `output:` with the caller's overrides, checked.
struct Settings {
  bool video = true, gif = false, frames = false, plots = true, keyframes = true, replay = true;
  int width = 0, height = 0;
  double fps = 30;
  std::filesystem::path output_dir;  ///< the final folder (out/SCENE unless given)
  bool pictures() const { return video || gif || frames; }
};

/// The settings of a run. Throws klimt::Error for an image size or a frame rate out of range.
Settings resolve_settings(const Scene& scene, const RunOptions& options);

/// The controller of a scene: its kind and error dynamics, the default gains taken at the start
/// pose, and the scene's per-joint gains resolved against the robots that own the joints.
sim::ControllerOptions controller_options(const Scene& scene, const Assembly& assembly);

/// The simulation of a planned scene: the world with the robot at its start pose and the
/// objects, and the controller following the plan's reference. Kept together because the
/// Simulation holds the World by reference.
struct SimulationSetup {
  std::unique_ptr<sim::World> world;
  std::unique_ptr<sim::Simulation> simulation;
};
SimulationSetup build_simulation(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                                 const std::vector<Eigen::Isometry3d>& object_poses);

/// The scene at its start as a frame (the robot, the objects, the planned TCP paths) with the
/// model and the objects' items in `setup` (pictures.cpp; the key frames and the replay use it).
void build_picture(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                   const std::vector<Eigen::Isometry3d>& object_poses, FramePipeline::Setup& setup);

/// The picture of the scene at its start (the robot, the objects, the planned TCP paths, the
/// camera) and a pipeline that renders and encodes it into `dir`; null when the run makes no
/// pictures.
std::unique_ptr<FramePipeline> start_pictures(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                                              const std::vector<Eigen::Isometry3d>& object_poses,
                                              const Settings& settings, const std::filesystem::path& dir);

/// Steps the simulation over the program and the settling time: attach/detach events at their
/// instants, a snapshot for `pictures` (may be null) every 1/fps, object positions at every
/// recorded sample, wall time per program entry, progress reports. A divergence becomes a
/// klimt::Error naming the entry, the time, the step and the body. Returns everything the outputs
/// need; the pictures go on rendering what is queued (finish_pictures waits for them).
RunData step_and_record(const Scene& scene, const Assembly& assembly, const ScenePlan& plan, SimulationSetup& sim,
                        FramePipeline* pictures, const Settings& settings,
                        const std::function<void(const RunProgress&)>& progress, Clock::time_point wall0,
                        const std::function<std::string()>& stop = {});

/// Waits for the pictures queued by step_and_record (the video's last frames rendered and
/// encoded): data.frames, the wait added to the settling's wall time, a last progress report.
/// The outputs that need no frame count are written before it, while the renderers drain.
void finish_pictures(FramePipeline* pictures, RunData& data, const std::function<void(const RunProgress&)>& progress,
                     Clock::time_point wall0);

/// Key frames: keyframes/NN.png, kKeyframeWidth x kKeyframeHeight, rendered through a
/// FramePipeline from data.poses at the start, at each attach/detach event and at the end (4 to
/// 6 pictures). Returns the files written (relative to `dir`); none when there are no poses.
constexpr int kKeyframeWidth = 320, kKeyframeHeight = 240;
std::vector<std::string> write_keyframes(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                                         const std::vector<Eigen::Isometry3d>& object_poses, const RunData& data,
                                         const std::filesystem::path& dir);

/// replay.glb in `dir`: the run as an animated glTF 2.0 binary (replay.cpp). Returns its size in
/// bytes.
std::size_t write_replay(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                         const std::vector<Eigen::Isometry3d>& object_poses, const RunData& data,
                         const std::filesystem::path& dir);

/// Writes trajectory.csv and the plots (when asked for) into `dir` and lists them (with the
/// video files) in data.files: what needs the recording only, not the frame count.
void write_data_files(RunData& data, const Settings& settings, const std::filesystem::path& dir);
/// Writes report.json and report.html into `dir` (after finish_pictures); fills data.wall_time;
/// returns the report's text.
std::string write_report(RunData& data, const std::filesystem::path& dir, Clock::time_point wall0);

}  // namespace klimt::run
