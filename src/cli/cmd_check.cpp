// klimt check MODEL [--strict]
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"

namespace klimt::cli {

void add_check(CLI::App& app, Globals& globals, Action& action) {
  auto* sub = app.add_subcommand("check", "Validate a robot file (exit 0 when valid, 1 when not)");
  auto model = std::make_shared<std::string>();
  auto strict = std::make_shared<bool>(false);
  sub->add_option("MODEL", *model, "Robot file (.urdf or .yaml)")->required();
  sub->add_flag("--strict", *strict, "Treat warnings as errors");
  add_package_path(sub, globals);
  sub->callback([&globals, &action, model, strict] {
    action = [&globals, model, strict] {
      if (*strict) set_warning_handler([](const std::string& w) { throw Error(w + " (--strict)"); });
      const Chain chain = load_chain(*model, globals);
      const Model m = compile(chain);
      std::cout << "ok: " << *model << ": '" << m.name << "', " << m.nv << " independent dof, "
                << m.joints.size() << " joints, " << m.couplings.size() << " dependent\n";
      return 0;
    };
  });
}

}  // namespace klimt::cli
