// klimt serve [--listen ADDR] [--token-file F] [--data DIR ...] [--max-worlds N] [--max-models N]
//             [--max-message-mb M] [--grace-ms MS] [--port-file F] [--work-dir DIR]
// The gRPC server (include/klimt/server.hpp) until SIGINT or SIGTERM; then a graceful shutdown,
// exit 0.
#include <signal.h>

#include <cstdio>
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/server.hpp"

namespace klimt::cli {
namespace {

struct ServeArgs {
  Globals globals;
  server::Options options;
  std::string token_file, port_file;
};

std::string read_token(const std::string& path) {
  std::string token = read_text_file(path);
  while (!token.empty() && (token.back() == '\n' || token.back() == '\r' || token.back() == ' ')) token.pop_back();
  if (token.empty()) throw Error("--token-file: '" + path + "' holds no token");
  return token;
}

int run_serve(const ServeArgs& a) {
  server::Options o = a.options;
  o.package_path = a.globals.package_path;
  if (!a.token_file.empty()) o.token = read_token(a.token_file);
  // SIGINT and SIGTERM wait for sigwait below: blocked before any server thread starts, so that
  // every thread inherits the mask and none is interrupted in a call.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  server::Server srv(o);
  if (!a.port_file.empty()) write_file_atomically(a.port_file, std::to_string(srv.port()) + "\n");
  std::printf("klimt serve: listening on %s\n", srv.address().c_str());
  if (o.listen.rfind("0.0.0.0", 0) == 0 || o.listen.rfind("[::]", 0) == 0)
    std::printf("klimt serve: warning: listening on all interfaces%s\n", o.token.empty() ? " without a token" : "");
  std::fflush(stdout);
  int sig = 0;
  sigwait(&signals, &sig);
  std::printf("klimt serve: %s, shutting down\n", sig == SIGINT ? "SIGINT" : "SIGTERM");
  std::fflush(stdout);
  srv.shutdown();
  return 0;
}

}  // namespace

void add_serve(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("serve", "Serve models, worlds, pictures and scene runs over gRPC (proto/klimt/v1/klimt.proto)");
  auto a = std::make_shared<ServeArgs>();
  sub->add_option("--listen", a->options.listen,
                  "HOST:PORT (port 0: a free one) or unix:PATH; all interfaces only when asked for (0.0.0.0:PORT)")
      ->capture_default_str();
  sub->add_option("--token-file", a->token_file, "File holding the token clients must send (authorization: Bearer TOKEN)");
  sub->add_option("--data", a->options.data_dirs, "Folder whose robots, scenes and meshes requests may name (repeatable)");
  sub->add_option("--max-worlds", a->options.max_worlds, "Most worlds at a time")->capture_default_str();
  sub->add_option("--max-models", a->options.max_models, "Most loaded models at a time")->capture_default_str();
  sub->add_option("--max-message-mb", a->options.max_message_mb, "Largest message either way, MiB")->capture_default_str();
  sub->add_option("--grace-ms", a->options.grace_ms,
                  "How long a gone client's worlds and models are kept, ms")->capture_default_str();
  sub->add_option("--compute-threads", a->options.compute_threads, "Calls computing at once (0: the cores)")
      ->capture_default_str();
  sub->add_option("--work-dir", a->options.work_dir, "Where scene runs write their outputs (default: a temporary folder)");
  sub->add_option("--port-file", a->port_file, "Write the bound port to this file once listening");
  bind_run(sub, action, a, run_serve);
}

}  // namespace klimt::cli
