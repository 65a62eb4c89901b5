// klimt: the command-line tool. Thin over the library: parse, call, print.
// Exit codes: 0 ok, 1 bad input or failed run, 2 usage.
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"

int klimt::cli::run_command_line(int argc, char** argv) {
  CLI::App app{"klimt: model, compose and compute robot manipulators and grippers"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "klimt 0.1.0");
  klimt::cli::Action action;
  klimt::cli::add_info(app, action);
  klimt::cli::add_check(app, action);
  klimt::cli::add_fk(app, action);
  klimt::cli::add_convert(app, action);
  klimt::cli::add_import(app, action);
  klimt::cli::add_mount(app, action);
  klimt::cli::add_ik(app, action);
  klimt::cli::add_plan(app, action);
  klimt::cli::add_simulate(app, action);
  klimt::cli::add_run(app, action);
  klimt::cli::add_render(app, action);
  klimt::cli::add_sweep(app, action);
  klimt::cli::add_response(app, action);
  klimt::cli::add_library(app, action);
#ifdef KLIMT_HAVE_SERVER
  klimt::cli::add_serve(app, action);
#else
  // Built without gRPC: say so instead of "unknown subcommand".
  app.add_subcommand("serve", "The gRPC server (not in this build: configured without gRPC)")
      ->allow_extras()
      ->callback([&action] {
        action = [] {
          std::cerr << "error: klimt serve: this klimt was built without gRPC (apt-get install libgrpc++-dev "
                       "protobuf-compiler-grpc, then configure again)\n";
          return 1;
        };
      });
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);  // --help, --version
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    return action ? action() : 2;
  } catch (const klimt::Error& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return 1;
  }
}

int main(int argc, char** argv) { return klimt::cli::run_command_line(argc, argv); }
