// klimt mount HOST RTCP GUEST -o OUT.yaml  and  klimt separate ASSEMBLY GUEST -o DIR
#include <filesystem>
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"

namespace klimt::cli {
namespace {

struct MountArgs {
  Globals globals;
  std::string host, rtcp, guest, out;
};

struct SeparateArgs {
  Globals globals;
  std::string assembly, guest, dir;
};

int run_mount(const MountArgs& a) {
  const Chain h = load_chain(a.host, a.globals);
  const Chain g = load_chain(a.guest, a.globals);
  compile(h);
  compile(g);
  const Chain k = mount(h, a.rtcp, g);
  compile(k);
  save_robot(k, a.out);
  std::cout << "wrote " << a.out << "\n";
  return 0;
}

int run_separate(const SeparateArgs& a) {
  const Chain k = load_chain(a.assembly, a.globals);
  auto [host, g] = separate(k, a.guest);
  compile(host);
  compile(g);
  std::filesystem::create_directories(a.dir);
  const std::string host_file = (std::filesystem::path(a.dir) / (host.name + ".yaml")).string();
  const std::string guest_file = (std::filesystem::path(a.dir) / (g.name + ".yaml")).string();
  if (host_file == guest_file) throw Error(a.assembly + ": host and guest are both named '" + host.name + "'");
  save_robot(host, host_file);
  save_robot(g, guest_file);
  std::cout << "wrote " << host_file << "\nwrote " << guest_file << "\n";
  return 0;
}

}  // namespace

void add_mount(CLI::App& app, Action& action) {
  {
    auto* sub = app.add_subcommand("mount", "Mount GUEST on the RTCP of HOST and write the assembly");
    auto a = std::make_shared<MountArgs>();
    sub->add_option("HOST", a->host, "Host robot file")->required();
    sub->add_option("RTCP", a->rtcp, "End effector of the host (an RTCP)")->required();
    sub->add_option("GUEST", a->guest, "Guest robot file (e.g. a gripper)")->required();
    sub->add_option("-o,--output", a->out, "Assembly file to write (.yaml)")->required();
    bind_run(sub, action, a, run_mount);
  }
  {
    auto* sub = app.add_subcommand("separate", "Separate a mounted chain from an assembly");
    auto a = std::make_shared<SeparateArgs>();
    sub->add_option("ASSEMBLY", a->assembly, "Assembly file written by `klimt mount`")->required();
    sub->add_option("GUEST_PREFIX", a->guest, "Name of the mounted chain (its prefix)")->required();
    sub->add_option("-o,--output", a->dir, "Folder for HOST.yaml and GUEST.yaml")->required();
    bind_run(sub, action, a, run_separate);
  }
}

}  // namespace klimt::cli
