// klimt convert IN OUT  (URDF <-> klimt YAML by extension)
#include <iostream>

#include "cli/common.hpp"

namespace klimt::cli {

void add_convert(CLI::App& app, Globals& globals, Action& action) {
  auto* sub = app.add_subcommand("convert", "Convert between URDF and klimt YAML (by extension)");
  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  sub->add_option("IN", *in, "Input robot file")->required();
  sub->add_option("OUT", *out, "Output robot file (.urdf or .yaml)")->required();
  add_package_path(sub, globals);
  sub->callback([&globals, &action, in, out] {
    action = [&globals, in, out] {
      const Chain chain = load_chain(*in, globals);
      compile(chain);  // never write what would not load again
      save_robot(chain, *out);
      std::cout << "wrote " << *out << "\n";
      return 0;
    };
  });
}

}  // namespace klimt::cli
