// The klimt gRPC service (issue 16): one process holding models and worlds for several clients.
// The contract is proto/klimt/v1/klimt.proto; `klimt serve` (src/cli/cmd_serve.cpp) runs a
// Server until SIGINT or SIGTERM; clients: include/klimt/client.hpp, the Python klimt.client.
//
//   klimt::server::Options options;
//   options.listen = "127.0.0.1:0";              // any free port on the loopback interface
//   options.data_dirs = {"/srv/robots"};         // the only folders paths may name
//   klimt::server::Server server(options);       // listening once constructed
//   std::cout << server.port() << "\n";
//   ...
//   server.shutdown();                           // running calls finish or end with CANCELLED
//
// No gRPC type appears here.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace klimt::server {

struct Options {
  /// "HOST:PORT" (port 0: a free one) or "unix:PATH". The default listens on the loopback
  /// interface only; all interfaces (0.0.0.0, [::]) only when asked for.
  std::string listen = "127.0.0.1:50051";
  /// When not empty, every call must carry `authorization: Bearer TOKEN` metadata.
  std::string token;
  /// The folders whose files (robots, scenes, meshes) requests may name; none: every path is
  /// refused (models then come as bytes).
  std::vector<std::string> data_dirs;
  /// Folders searched for package:// mesh URIs (the files found must still lie in data_dirs).
  std::vector<std::string> package_path;
  int max_worlds = 64;
  int max_models = 64;
  /// Largest message either way, MiB; rendered images go in chunks below it.
  int max_message_mb = 4;
  /// How long the worlds and models of a client whose session ended are kept (milliseconds),
  /// so that a client that reconnects finds them.
  int grace_ms = 10000;
  /// Calls that compute at the same time; 0: the number of cores.
  int compute_threads = 0;
  /// Where scene runs write their outputs (a folder per run); empty: a temporary folder.
  std::string work_dir;
};

class Server {
 public:
  /// Checks the options, binds and starts serving. Throws klimt::Error naming the option when
  /// one is bad or the address cannot be bound.
  explicit Server(const Options& options);
  ~Server();  ///< shuts down if shutdown() was not called
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The bound address, e.g. "127.0.0.1:43121" or "unix:/tmp/klimt.sock".
  const std::string& address() const;
  /// The bound TCP port (0 for a Unix socket).
  int port() const;
  /// Stops accepting calls, lets running ones finish (streams and waiting lockstep steps end
  /// with CANCELLED; a long Step stops at a step boundary), then releases everything. Waits at
  /// most `deadline_seconds` for the running calls. Idempotent.
  void shutdown(double deadline_seconds = 5);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace klimt::server
