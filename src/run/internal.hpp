// What the stages of a scene run share inside src/run (not part of the public API).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "klimt/scene.hpp"
#include "run/frame_pipeline.hpp"

namespace klimt::run {

/// Checks the start (robots apart, each free of itself) and the planned reference (moving links
/// against static objects and the ground) with the simulation's collision shapes. Throws
/// klimt::Error naming the program entry, the time, the links or the object.
void check_collisions(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                      const std::vector<Eigen::Isometry3d>& object_poses);

/// The entry of the plan that runs at time t (the last one started by then), or -1.
int entry_at(const ScenePlan& plan, double t);

/// "at t = 1.2340 s"
std::string at_time(double t);

/// Everything a run produced, for the metrics, the report, the CSV and the plots.
struct RunData {
  const Scene* scene = nullptr;
  const Assembly* assembly = nullptr;
  const ScenePlan* plan = nullptr;
  sim::Recording recording;
  sim::Summary summary;
  /// At each recorded sample: the planned velocities of every joint (Recording order) and the
  /// planned torques of the independent joints (inverse dynamics of the plan, no contacts).
  std::vector<Eigen::VectorXd> qd_plan, tau_plan;
  /// At each recorded sample: object positions (world), in scene order.
  std::vector<std::vector<Eigen::Vector3d>> object_positions;
  std::vector<Eigen::Isometry3d> object_start, object_end;
  std::vector<double> entry_wall;  ///< wall seconds spent in each program entry
  double duration = 0;             ///< simulated seconds (program and settling)
  double settle_wall = 0;          ///< wall seconds of the settling after the program
  double wall_time = 0;            ///< the whole run
  double dt = 0;
  long steps = 0;
  /// The bodies' and objects' poses, contacts and caption every 1/pose_rate of simulated time
  /// (and at the last step), for the key frames and the replay; empty when neither is written.
  /// Read from the world between steps: the simulation does not see it.
  std::vector<FramePipeline::Snapshot> poses;
  double pose_rate = 30;
  // Video.
  bool video = false;
  int frames = 0, width = 0, height = 0;
  double fps = 0;
  std::vector<std::string> files;  ///< written, relative to the output folder
};

/// Fills the planned velocities and torques of `data` from its plan at the recorded times.
void planned_at_samples(RunData& data);

/// report.json (the metrics of README's scene-run section).
std::string report_json(const RunData& data);
/// trajectory.csv: planned and simulated q, qd and tau of every joint.
std::string trajectory_csv(const RunData& data);
/// Plots as PNG into `dir` (joint_positions.png, joint_velocities.png, joint_torques.png,
/// tracking_error.png); returns the file names written.
std::vector<std::string> write_plots(const RunData& data, const std::string& dir, int width, int height);

/// A curve over a scatter plot (a reference such as a datasheet's reach).
struct ScatterCurve {
  std::vector<double> x, y;
  std::string label;
  bool dashed = false;
};
/// Points (x, y) on equal axes with reference curves, as a PNG at `path` (the library's
/// workspace side view). Throws klimt::Error when PLplot cannot write it.
void write_scatter_plot(const std::string& path, const std::string& title, const std::string& x_label,
                        const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y,
                        const std::vector<ScatterCurve>& curves);

}  // namespace klimt::run
