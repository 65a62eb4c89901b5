// klimt check MODEL [--strict]
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"

namespace klimt::cli {
namespace {

struct CheckArgs {
  Globals globals;
  std::string model;
  bool strict = false;
};

int run_check(const CheckArgs& a) {
  if (a.strict) set_warning_handler([](const std::string& w) { throw Error(w + " (--strict)"); });
  const Chain chain = load_chain(a.model, a.globals);
  const Model m = compile(chain);
  std::cout << "ok: " << a.model << ": '" << m.name << "', " << m.nv << " independent dof, " << m.joints.size()
            << " joints, " << m.couplings.size() << " dependent\n";
  return 0;
}

}  // namespace

void add_check(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("check", "Validate a robot file (exit 0 when valid, 1 when not)");
  auto a = std::make_shared<CheckArgs>();
  sub->add_option("MODEL", a->model, "Robot file (.urdf or .yaml)")->required();
  sub->add_flag("--strict", a->strict, "Treat warnings as errors");
  bind_run(sub, action, a, run_check);
}

}  // namespace klimt::cli
