// klimt mount HOST RTCP GUEST -o OUT.yaml  and  klimt separate ASSEMBLY GUEST -o DIR
#include <filesystem>
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"

namespace klimt::cli {

void add_mount(CLI::App& app, Globals& globals, Action& action) {
  {
    auto* sub = app.add_subcommand("mount", "Mount GUEST on the RTCP of HOST and write the assembly");
    auto host = std::make_shared<std::string>();
    auto rtcp = std::make_shared<std::string>();
    auto guest = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    sub->add_option("HOST", *host, "Host robot file")->required();
    sub->add_option("RTCP", *rtcp, "End effector of the host (an RTCP)")->required();
    sub->add_option("GUEST", *guest, "Guest robot file (e.g. a gripper)")->required();
    sub->add_option("-o,--output", *out, "Assembly file to write (.yaml)")->required();
    add_package_path(sub, globals);
    sub->callback([&globals, &action, host, rtcp, guest, out] {
      action = [&globals, host, rtcp, guest, out] {
        const Chain h = load_chain(*host, globals);
        const Chain g = load_chain(*guest, globals);
        compile(h);
        compile(g);
        const Chain k = mount(h, *rtcp, g);
        compile(k);
        save_robot(k, *out);
        std::cout << "wrote " << *out << "\n";
        return 0;
      };
    });
  }
  {
    auto* sub = app.add_subcommand("separate", "Separate a mounted chain from an assembly");
    auto assembly = std::make_shared<std::string>();
    auto guest = std::make_shared<std::string>();
    auto dir = std::make_shared<std::string>();
    sub->add_option("ASSEMBLY", *assembly, "Assembly file written by `klimt mount`")->required();
    sub->add_option("GUEST_PREFIX", *guest, "Name of the mounted chain (its prefix)")->required();
    sub->add_option("-o,--output", *dir, "Folder for HOST.yaml and GUEST.yaml")->required();
    add_package_path(sub, globals);
    sub->callback([&globals, &action, assembly, guest, dir] {
      action = [&globals, assembly, guest, dir] {
        const Chain k = load_chain(*assembly, globals);
        auto [host, g] = separate(k, *guest);
        compile(host);
        compile(g);
        std::filesystem::create_directories(*dir);
        const std::string host_file = (std::filesystem::path(*dir) / (host.name + ".yaml")).string();
        const std::string guest_file = (std::filesystem::path(*dir) / (g.name + ".yaml")).string();
        if (host_file == guest_file) throw Error(*assembly + ": host and guest are both named '" + host.name + "'");
        save_robot(host, host_file);
        save_robot(g, guest_file);
        std::cout << "wrote " << host_file << "\nwrote " << guest_file << "\n";
        return 0;
      };
    });
  }
}

}  // namespace klimt::cli
