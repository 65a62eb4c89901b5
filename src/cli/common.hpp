// Shared pieces of the subcommands: the one way they are written, loading, parsing lists and
// joint values, JSON of poses.
//
// Every subcommand is three things: an `XArgs` struct (its options and positional arguments as
// plain fields, with their defaults), `int run_x(const XArgs&)` (the work; returns the exit code)
// and `add_x(app, action)`, which only binds CLI11 options to the fields and, through bind_run(),
// makes `run_x` the action when that subcommand is chosen.
#pragma once

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "klimt/chain.hpp"
#include "klimt/io.hpp"
#include "klimt/model.hpp"

namespace klimt::cli {

/// Options every subcommand shares; each XArgs holds one as `globals`.
struct Globals {
  std::vector<std::string> package_path;
};

/// What a subcommand does once its arguments are parsed; returns the exit code.
using Action = std::function<int()>;

/// Adds `--package-path` to a subcommand.
void add_package_path(CLI::App* sub, Globals& globals);

/// Finishes a subcommand's binding: adds `--package-path` (the last option in its help) and makes
/// `run(*args)` the action once CLI11 chose this subcommand. The callback owns `args`, whose fields
/// the options write into, so they live as long as the app.
template <class Args>
void bind_run(CLI::App* sub, Action& action, std::shared_ptr<Args> args, int (*run)(const Args&)) {
  add_package_path(sub, args->globals);
  sub->callback([&action, args, run] { action = [args, run] { return run(*args); }; });
}

Chain load_chain(const std::string& path, const Globals& globals);

/// The whole command line (main.cpp): parses argv, runs the command, prints an error as one
/// line and returns the exit code. `klimt sweep` calls it in its forked workers.
int run_command_line(int argc, char** argv);

/// The whole text of a file. Throws klimt::Error naming the path when it cannot be read.
std::string read_text_file(const std::string& path);

/// `text` split at `sep`, each item without the spaces and tabs around it; empty items are kept.
std::vector<std::string> split(const std::string& text, char sep);

/// One finite number of klimt's number grammar (src/io/number.hpp): `0.5`, `-1e-3`, `pi/2`.
/// Throws klimt::Error "WHAT: 'TEXT' is not a finite number" otherwise.
double parse_finite(const std::string& text, const std::string& what);

/// A comma-separated list of finite numbers (spaces around them ignored), as parse_finite reads
/// them; a bad item is named with its position: "WHAT value 2: 'x' is not a finite number".
std::vector<double> parse_numbers(const std::string& text, const std::string& what);

/// Joint values: "V1,V2,..." (independent joints in order) or "NAME=V,..." (joint or link
/// names; others keep their initial values). Values are numbers as parse_numbers reads them.
/// Throws klimt::Error on a bad list.
Eigen::VectorXd parse_q(const Model& model, const std::string& spec);

/// {"frame", "xyz", "quat_wxyz", "matrix"} of a pose.
nlohmann::json pose_json(const std::string& name, const Eigen::Isometry3d& X);

void add_info(CLI::App& app, Action& action);
void add_check(CLI::App& app, Action& action);
void add_fk(CLI::App& app, Action& action);
void add_convert(CLI::App& app, Action& action);
void add_import(CLI::App& app, Action& action);  // CAD parts into a chain (issue 12)
void add_mount(CLI::App& app, Action& action);  // mount and separate
void add_ik(CLI::App& app, Action& action);     // ik and ik-bench
void add_plan(CLI::App& app, Action& action);
void add_simulate(CLI::App& app, Action& action);
void add_run(CLI::App& app, Action& action);
void add_render(CLI::App& app, Action& action);
void add_sweep(CLI::App& app, Action& action);  // sweep and compare
void add_response(CLI::App& app, Action& action);
void add_library(CLI::App& app, Action& action);  // library list, show, sheet
void add_serve(CLI::App& app, Action& action);    // the gRPC server (only when built with gRPC)

}  // namespace klimt::cli
