// Server: binds, builds the gRPC server around the service, releases expired sessions, shuts
// down in order (no new calls, running ones finish, then the worlds go).
#include <grpcpp/resource_quota.h>
#include <unistd.h>

#include <filesystem>
#include <thread>

#include "klimt/error.hpp"
#include "server/internal.hpp"

namespace klimt::server {

namespace fs = std::filesystem;

struct Server::Impl {
  Options options;
  std::string address;
  int port = 0;
  Registry registry;
  std::unique_ptr<Compute> compute;
  std::unique_ptr<RenderThread> renderer;
  std::atomic<bool> stopping{false};
  std::unique_ptr<grpc::Service> service;
  std::unique_ptr<grpc::Server> server;
  std::thread janitor;
  std::mutex janitor_mutex;
  std::condition_variable janitor_cv;
  bool temporary_work_dir = false;
  bool shut = false;
};

namespace {

Options checked(Options o) {
  if (o.listen.empty()) throw Error("--listen: empty address");
  if (o.max_worlds < 1) throw Error("--max-worlds: " + std::to_string(o.max_worlds) + ", expected at least 1");
  if (o.max_models < 1) throw Error("--max-models: " + std::to_string(o.max_models) + ", expected at least 1");
  if (o.max_message_mb < 1 || o.max_message_mb > 1024)
    throw Error("--max-message-mb: " + std::to_string(o.max_message_mb) + ", expected 1 .. 1024");
  if (o.grace_ms < 0) throw Error("--grace-ms: " + std::to_string(o.grace_ms) + ", expected >= 0");
  for (const std::string& d : o.data_dirs)
    if (!fs::is_directory(d)) throw Error("--data: '" + d + "' is not a folder");
  if (o.compute_threads <= 0) o.compute_threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return o;
}

}  // namespace

Server::Server(const Options& options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = checked(options);
  if (s.options.work_dir.empty()) {
    s.options.work_dir = (fs::temp_directory_path() / ("klimt-serve-" + std::to_string(getpid()))).string();
    s.temporary_work_dir = true;
  }
  fs::create_directories(s.options.work_dir);
  s.compute = std::make_unique<Compute>(s.options.compute_threads);
  s.renderer = std::make_unique<RenderThread>();
  s.service = make_service(s.options, s.registry, *s.compute, *s.renderer, s.stopping);

  grpc::ServerBuilder builder;
  const int max_bytes = s.options.max_message_mb << 20;
  builder.SetMaxReceiveMessageSize(max_bytes);
  builder.SetMaxSendMessageSize(max_bytes);
  // Threads for the calls: streams (sessions, watchers, waiting lockstep steps) each hold one
  // while they last; the computing part is held to the cores by Compute.
  grpc::ResourceQuota quota("klimt-serve");
  quota.SetMaxThreads(512);
  builder.SetResourceQuota(quota);
  builder.SetSyncServerOption(grpc::ServerBuilder::SyncServerOption::NUM_CQS, 1);
  builder.SetSyncServerOption(grpc::ServerBuilder::SyncServerOption::MIN_POLLERS, 1);
  builder.SetSyncServerOption(grpc::ServerBuilder::SyncServerOption::MAX_POLLERS, s.options.compute_threads);
  // Notice a dead client within seconds even when it sends nothing.
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, 10000);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 5000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS, 1000);
  builder.AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 0);
  // gRPC shares ports by default (SO_REUSEPORT): a second server on the same port would start and
  // take half the connections. One server per port; a port in use is an error.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.AddListeningPort(s.options.listen, grpc::InsecureServerCredentials(), &s.port);
  builder.RegisterService(s.service.get());
  s.server = builder.BuildAndStart();
  if (!s.server || (s.port == 0 && s.options.listen.rfind("unix:", 0) != 0))
    throw Error("--listen: cannot listen on '" + s.options.listen + "' (address in use or not valid)");
  if (s.options.listen.rfind("unix:", 0) == 0) {
    s.address = s.options.listen;
    s.port = 0;
  } else {
    const auto colon = s.options.listen.rfind(':');
    s.address = s.options.listen.substr(0, colon) + ":" + std::to_string(s.port);
  }
  // Sessions whose client went: released once their grace period is over.
  s.janitor = std::thread([&s] {
    const auto period = std::chrono::milliseconds(std::clamp(s.options.grace_ms / 4, 10, 1000));
    std::unique_lock lock(s.janitor_mutex);
    while (!s.stopping) {
      s.janitor_cv.wait_for(lock, period);
      if (s.stopping) break;
      lock.unlock();
      s.registry.release_expired(std::chrono::milliseconds(s.options.grace_ms));
      lock.lock();
    }
  });
}

Server::~Server() { shutdown(); }

const std::string& Server::address() const { return impl_->address; }
int Server::port() const { return impl_->port; }

void Server::shutdown(double deadline_seconds) {
  Impl& s = *impl_;
  if (s.shut) return;
  s.shut = true;
  // First the flag: streams and lockstep waits see it and end; then gRPC stops taking calls and
  // waits for the running ones (a Step stops at its next step boundary).
  s.stopping = true;
  s.janitor_cv.notify_all();
  s.server->Shutdown(std::chrono::system_clock::now() +
                     std::chrono::milliseconds(static_cast<long>(deadline_seconds * 1000)));
  s.server->Wait();
  if (s.janitor.joinable()) s.janitor.join();
  s.registry.release_all();
  s.renderer.reset();
  if (s.temporary_work_dir) {
    std::error_code ec;
    fs::remove_all(s.options.work_dir, ec);
  }
}

}  // namespace klimt::server
