// Shared pieces of the subcommands: loading, parsing lists and joint values, JSON of poses.
#pragma once

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "klimt/chain.hpp"
#include "klimt/io.hpp"
#include "klimt/model.hpp"

namespace klimt::cli {

/// Options every subcommand shares.
struct Globals {
  std::vector<std::string> package_path;
};

/// What a subcommand does once its arguments are parsed; returns the exit code.
using Action = std::function<int()>;

/// Adds `--package-path` to a subcommand.
void add_package_path(CLI::App* sub, Globals& globals);

Chain load_chain(const std::string& path, const Globals& globals);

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

void add_info(CLI::App& app, Globals& globals, Action& action);
void add_check(CLI::App& app, Globals& globals, Action& action);
void add_fk(CLI::App& app, Globals& globals, Action& action);
void add_convert(CLI::App& app, Globals& globals, Action& action);
void add_mount(CLI::App& app, Globals& globals, Action& action);
void add_ik(CLI::App& app, Globals& globals, Action& action);
void add_plan(CLI::App& app, Globals& globals, Action& action);
void add_simulate(CLI::App& app, Globals& globals, Action& action);
void add_run(CLI::App& app, Globals& globals, Action& action);
void add_render(CLI::App& app, Globals& globals, Action& action);

}  // namespace klimt::cli
