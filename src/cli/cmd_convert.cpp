// klimt convert IN OUT  (URDF <-> klimt YAML by extension)
#include <iostream>

#include "cli/common.hpp"

namespace klimt::cli {
namespace {

struct ConvertArgs {
  Globals globals;
  std::string in, out;
};

int run_convert(const ConvertArgs& a) {
  const Chain chain = load_chain(a.in, a.globals);
  compile(chain);  // never write what would not load again
  save_robot(chain, a.out);
  std::cout << "wrote " << a.out << "\n";
  return 0;
}

}  // namespace

void add_convert(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("convert", "Convert between URDF and klimt YAML (by extension)");
  auto a = std::make_shared<ConvertArgs>();
  sub->add_option("IN", a->in, "Input robot file")->required();
  sub->add_option("OUT", a->out, "Output robot file (.urdf or .yaml)")->required();
  bind_run(sub, action, a, run_convert);
}

}  // namespace klimt::cli
