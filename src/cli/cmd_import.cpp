// klimt import CAD_FILE [--map MAP.yaml -o robot.yaml]  (CAD parts into a chain, issue 12)
#include <cstdio>
#include <iostream>

#include "cli/common.hpp"
#include "klimt/cad.hpp"
#include "klimt/error.hpp"

namespace klimt::cli {
namespace {

struct ImportArgs {
  Globals globals;
  std::string cad, map, out;
};

int run_import(const ImportArgs& a) {
  if (a.map.empty()) {
    // The node tree, so that a user can write the map.
    for (const cad::Node& n : cad::list_nodes(a.cad)) {
      std::cout << std::string(static_cast<std::size_t>(2 * n.depth), ' ') << n.name << " (" << n.type << "), "
                << n.triangles << " triangles";
      if (!n.bounds.isEmpty()) {
        char b[160];
        std::snprintf(b, sizeof b, ", box [%.4g %.4g %.4g] .. [%.4g %.4g %.4g]", n.bounds.min().x(), n.bounds.min().y(),
                      n.bounds.min().z(), n.bounds.max().x(), n.bounds.max().y(), n.bounds.max().z());
        std::cout << b;
      }
      std::cout << "\n";
    }
    return 0;
  }
  if (a.out.empty()) throw klimt::Error("import: --map needs -o OUT.yaml");
  const Chain chain = cad::import_cad(a.cad, a.map, a.out);
  compile(chain);
  std::cout << "wrote " << a.out << " (" << chain.links.size() << " links)\n";
  return 0;
}

}  // namespace

void add_import(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("import", "Turn a CAD file's parts (VRML, Inventor) into a robot through a map; "
                                           "without --map, list the file's named nodes");
  auto a = std::make_shared<ImportArgs>();
  sub->add_option("CAD_FILE", a->cad, "VRML97, VRML 1.0 or Open Inventor file")->required();
  sub->add_option("--map", a->map, "YAML map: links, their nodes and joints (see README)");
  sub->add_option("-o,--output", a->out, "Output klimt YAML robot (meshes written beside it)");
  bind_run(sub, action, a, run_import);
}

}  // namespace klimt::cli
