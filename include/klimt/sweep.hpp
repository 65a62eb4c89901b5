// Sweeps: variants of one scene run side by side, and the table that compares them.
//
//   Sweep s = read_sweep("scenes/sweeps/box_mass.yaml");   // checked strictly, every variant built
//   SweepResult r = run_sweep(s, {.output_dir = "out/box_mass", .jobs = 2});
//
// A sweep file names a base scene and what varies (keys of the scene file, keys of a robot's
// model file, or the model file itself), the metrics to collect and how to rank the variants.
// Each variant is an ordinary scene run (`klimt run`) in a process of its own, in DIR/variants/NNN/;
// DIR/results.csv and DIR/results.json grow atomically as variants finish, and DIR/report.html
// shows them. See README, "Sweeps and comparisons".
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "klimt/io.hpp"

namespace klimt::sweep {

/// One thing that varies: a key of the scene file (`robot` empty), a key of a robot's model file,
/// or (`path` empty) the model file of a robot.
struct Axis {
  std::string robot, path;
  std::string label;                ///< the column's name: PATH, ROBOT:PATH or ROBOT:model
  std::vector<std::string> values;  ///< YAML text of each value; model swaps: the files, resolved
  std::vector<std::string> value_where;  ///< "SWEEP:LINE" of each value
  std::string where;                     ///< "SWEEP:LINE" of the axis
};

enum class Mode { Grid, Zip, Random };

struct Rank {
  std::string by;           ///< a metric
  bool descending = false;  ///< false: the smallest value ranks first
  std::string where;        ///< "" or a condition: `METRIC`, `not METRIC`, `METRIC < 0.01`, joined by `and`
  std::string at;           ///< "SWEEP:LINE"
};

/// One variant: an index into the expansion and one value (YAML text) per axis.
struct Variant {
  int index = 0;
  std::string id;  ///< zero-padded index, the folder's name: "007"
  std::vector<std::string> values;
};

struct Sweep {
  std::string name;    ///< `name:`, else the file's stem; the output folder is out/NAME
  std::string source;  ///< the sweep file
  std::string scene;   ///< the base scene, resolved against the sweep file's folder
  std::string text;    ///< the sweep file's text (shown in the report)
  std::vector<Axis> axes;
  Mode mode = Mode::Grid;
  int samples = 0;         ///< Random
  std::uint64_t seed = 0;  ///< Random
  std::vector<std::string> metrics;
  Rank rank;
  std::vector<Variant> variants;  ///< the expansion, in order
};

/// Reads a sweep file and checks it completely before anything runs: unknown keys, a scene
/// path or a model path that matches nothing (named), a value of the wrong type for its key (the
/// scene's or robot file's own reader judges every value), an empty expansion, unknown metrics.
/// Throws klimt::Error "SWEEP:LINE: reason".
Sweep read_sweep(const std::string& path, const LoadOptions& load = {});
Sweep read_sweep_text(const std::string& text, const std::string& source, const LoadOptions& load = {});

/// `klimt compare`: one scene, its robot `robot` (empty: the robot on the ground) replaced by each
/// model in turn, and the gripper `gripper` (empty: the robot mounted on it) by each of
/// `gripper_models` (a grid when both are given). Paths as the user gave them (relative to the
/// working directory).
Sweep compare_sweep(const std::string& scene, const std::string& robot, const std::vector<std::string>& robot_models,
                    const std::string& gripper, const std::vector<std::string>& gripper_models,
                    const LoadOptions& load = {});

struct Progress {
  int done = 0, total = 0, failed = 0, running = 0;
  double wall_time = 0;
  std::string last;  ///< "007 ok 2.1 s" of the variant that finished last
};

struct SweepOptions {
  std::string output_dir;  ///< empty: out/NAME
  int jobs = 0;            ///< worker processes on this machine; 0: the cores (1 per rank under MPI)
  bool resume = false;     ///< keep the variants DIR/results.json already holds for the same inputs
  bool video = true, plots = true;  ///< false: --no-video / --no-plots for every run
  /// Guards of every variant's run (`klimt run --timeout / --max-memory`); 0: none. A variant
  /// stopped by one is recorded as failed with the guard's message, and the others go on.
  double timeout_s = 0, max_memory_mb = 0;
  LoadOptions load;                 ///< package_path is passed on to the runs
  std::string klimt;                ///< the klimt executable that runs each variant; empty: this process's
  /// klimt's command line as a function (the CLI's own main): where given, `klimt` is empty and
  /// this process has one thread, each variant runs in a forked child that calls it with `klimt
  /// run ...` instead of executing klimt again. That saves the process start of every variant
  /// (about 0.12 s here: loading and initialising some 170 shared libraries, a quarter of a
  /// short run) and changes nothing else: the child is a process of its own, with its own log,
  /// exit status and output folder, started from the same state each time.
  std::function<int(int argc, char** argv)> in_process;
  std::function<void(const Progress&)> progress;
};

struct SweepResult {
  std::string output_dir;
  int total = 0, ok = 0, failed = 0, skipped = 0;  ///< skipped: kept from an earlier run (--resume)
  bool interrupted = false;                        ///< SIGINT/SIGTERM: finished variants kept
  std::string results_json;                        ///< the text of results.json
};

/// Runs the variants in worker processes (or over MPI ranks, see run_sweep_mpi) and writes
/// results.csv, results.json and report.html into the output folder. A variant that fails or
/// whose process crashes is recorded with its error; the others go on. Throws klimt::Error only
/// for what stops the whole sweep (an output folder that cannot be written).
SweepResult run_sweep(const Sweep& sweep, const SweepOptions& options);

/// Whether this process was started by mpirun with more than one rank (and klimt was built with
/// MPI). Then run_sweep distributes the variants over the ranks: rank 0 hands them out one at a
/// time and gathers the results; the other ranks run what they are given and return an empty
/// result.
bool under_mpi();

}  // namespace klimt::sweep
