// klimt check FILE [--strict]: a robot, scene or sweep file checked for everything a run needs
// (klimt/check.hpp), without simulating.
#include <iostream>

#include "cli/common.hpp"
#include "klimt/check.hpp"
#include "klimt/error.hpp"

namespace klimt::cli {
namespace {

struct CheckArgs {
  Globals globals;
  std::string file;
  bool strict = false;
};

int run_check(const CheckArgs& a) {
  LoadOptions options;
  options.package_path = a.globals.package_path;
  const CheckReport r = sweep::check_file(a.file, options);
  for (const std::string& w : r.warnings) std::cerr << (a.strict ? "error: " : "warning: ") << w << (a.strict ? " (--strict)\n" : "\n");
  for (const std::string& e : r.errors) std::cerr << "error: " << e << '\n';
  if (!r.ok(a.strict)) return 1;
  std::cout << "ok: " << a.file << ": " << r.summary << '\n';
  return 0;
}

}  // namespace

void add_check(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand(
      "check", "Check a robot, scene or sweep file for everything a run needs, without simulating (exit 0 when valid, 1 when not)");
  auto a = std::make_shared<CheckArgs>();
  sub->add_option("FILE", a->file, "Robot file (.urdf or .yaml), scene or sweep file (.yaml)")->required();
  sub->add_flag("--strict", a->strict, "Treat warnings as errors");
  bind_run(sub, action, a, run_check);
}

}  // namespace klimt::cli
