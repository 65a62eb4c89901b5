// The gRPC service of klimt serve: the class whose methods are the calls of
// proto/klimt/v1/klimt.proto, and the helpers they share. Internal to src/server: service.cpp
// (sessions, models, the caller's checks), service_worlds.cpp (worlds), service_runs.cpp
// (pictures, scene runs and their files).
#pragma once

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "klimt/error.hpp"
#include "klimt/ik.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/trajectory.hpp"
#include "server/internal.hpp"

namespace klimt::server {
namespace service_detail {

namespace fs = std::filesystem;
using grpc::ServerContext;
using grpc::Status;
using grpc::StatusCode;

inline constexpr const char* kVersion = "klimt 0.1.0";
inline constexpr std::int64_t kMaxSteps = 10'000'000;
inline constexpr int kMaxImageSide = 4096;

/// Runs a call's body and turns what it throws into the call's status; the server goes on.
template <class F>
Status guarded(F&& body) {
  try {
    body();
    return Status::OK;
  } catch (const RpcError& e) {
    return Status(e.code, e.message);
  } catch (const sim::DivergenceError& e) {
    return Status(StatusCode::ABORTED, e.what());
  } catch (const Error& e) {
    return Status(StatusCode::INVALID_ARGUMENT, e.what());
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::RESOURCE_EXHAUSTED, "out of memory");
  } catch (const std::exception& e) {
    return Status(StatusCode::INTERNAL, e.what());
  }
}

inline std::string metadata(const ServerContext* ctx, const char* key) {
  const auto& md = ctx->client_metadata();
  const auto it = md.find(key);
  return it == md.end() ? std::string() : std::string(it->second.data(), it->second.size());
}

inline bool same_secret(const std::string& a, const std::string& b) {
  // Constant time in the contents: a wrong token takes as long however much of it matches.
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i % (b.size() + 1)]);
  return diff == 0;
}

inline Eigen::VectorXd optional_vector(const google::protobuf::RepeatedField<double>& values, int size, const Eigen::VectorXd& fallback,
                                const std::string& what, const std::string& expected) {
  return values.empty() ? fallback : to_vector(values, size, what, expected);
}

inline std::string model_has(const Model& m, const char* what, int n) {
  return "the model '" + m.name + "' has " + what + " = " + std::to_string(n);
}

inline ProfileKind parse_profile(const std::string& text) {
  if (text.empty() || text == "trapezoidal") return ProfileKind::Trapezoidal;
  if (text == "double-s") return ProfileKind::DoubleS;
  if (text == "quintic") return ProfileKind::Quintic;
  invalid("Plan: profile is '" + text + "', expected 'trapezoidal', 'double-s' or 'quintic'");
}

inline IkOptions ik_options(const pb::IkOptions& o, const char* call) {
  IkOptions r;
  if (o.tolerance_position() > 0) r.tolerance_position = o.tolerance_position();
  if (o.tolerance_orientation() > 0) r.tolerance_orientation = o.tolerance_orientation();
  if (o.max_iterations() > 0) r.max_iterations = o.max_iterations();
  if (o.time_budget() > 0) r.time_budget = std::min(o.time_budget(), 60.0);
  if (o.max_restarts() > 0) r.max_restarts = o.max_restarts();
  if (o.max_restarts() < 0) r.max_restarts = 0;
  if (o.random_seed() != 0) r.seed = o.random_seed();
  const std::string& ns = o.null_space();
  if (ns.empty() || ns == "none") r.null_space = NullSpace::None;
  else if (ns == "seed") r.null_space = NullSpace::Seed;
  else if (ns == "mid-range") r.null_space = NullSpace::MidRange;
  else invalid(std::string(call) + ": options.null_space is '" + ns + "', expected 'none', 'seed' or 'mid-range'");
  if (o.null_space_gain() > 0) r.null_space_gain = o.null_space_gain();
  return r;
}

inline void put_ik(const IkResult& r, pb::IkReply* out) {
  put(out->mutable_q(), r.q);
  out->set_success(r.success);
  out->set_status(to_string(r.status));
  out->set_pos_error(r.pos_error);
  out->set_rot_error(r.rot_error);
  out->set_iterations(r.iterations);
  out->set_restarts(r.restarts);
  out->set_time_us(r.time_us);
  out->set_reason(r.reason);
}

}  // namespace service_detail

using namespace service_detail;  // only the service's own files include this header

class Service final : public pb::Klimt::Service {
 public:
  Service(const Options& options, Registry& registry, Compute& compute, RenderThread& renderer, std::atomic<bool>& stopping)
      : options_(options), reg_(registry), compute_(compute), renderer_(renderer), stopping_(stopping) {
    for (const std::string& d : options.data_dirs) data_dirs_.push_back(fs::weakly_canonical(fs::absolute(d)));
    work_dir_ = options.work_dir;
    load_.package_path = options.package_path;
  }

  // ---- Sessions ----

  Status Connect(ServerContext* ctx, const pb::ConnectRequest* req, grpc::ServerWriter<pb::ConnectEvent>* writer) override;

  Status ServerStatus(ServerContext* ctx, const pb::ServerStatusRequest*, pb::ServerStatusReply* reply) override;

  // ---- Models ----

  Status LoadModel(ServerContext* ctx, const pb::LoadModelRequest* req, pb::ModelDescription* reply) override;

  Status ModelInfo(ServerContext* ctx, const pb::ModelRef* req, pb::ModelDescription* reply) override;

  Status CloseModel(ServerContext* ctx, const pb::ModelRef* req, pb::Empty*) override;

  Status Fk(ServerContext* ctx, const pb::FkRequest* req, pb::FkReply* reply) override;

  Status Jacobian(ServerContext* ctx, const pb::JacobianRequest* req, pb::Matrix* reply) override;

  Status Ik(ServerContext* ctx, const pb::IkRequest* req, pb::IkReply* reply) override;

  Status IkBatch(ServerContext* ctx, const pb::IkBatchRequest* req, pb::IkBatchReply* reply) override;

  Status Plan(ServerContext* ctx, const pb::PlanRequest* req, pb::PlanReply* reply) override;

  // ---- Worlds ----

  Status CreateWorld(ServerContext* ctx, const pb::CreateWorldRequest* req, pb::WorldDescription* reply) override;

  Status JoinWorld(ServerContext* ctx, const pb::JoinWorldRequest* req, pb::WorldDescription* reply) override;

  Status SetState(ServerContext* ctx, const pb::SetStateRequest* req, pb::WorldState* reply) override;

  Status Step(ServerContext* ctx, const pb::StepRequest* req, pb::WorldState* reply) override;

  Status GetState(ServerContext* ctx, const pb::WorldRef* req, pb::WorldState* reply) override;

  Status Contacts(ServerContext* ctx, const pb::WorldRef* req, pb::ContactsReply* reply) override;

  Status CloseWorld(ServerContext* ctx, const pb::WorldRef* req, pb::Empty*) override;

  Status WatchWorld(ServerContext* ctx, const pb::WatchRequest* req, grpc::ServerWriter<pb::WorldState>* writer) override;

  // ---- Pictures and scene runs ----

  Status Render(ServerContext* ctx, const pb::RenderRequest* req, grpc::ServerWriter<pb::ImageChunk>* writer) override;

  Status RunScene(ServerContext* ctx, const pb::RunSceneRequest* req, grpc::ServerWriter<pb::RunSceneEvent>* writer) override;

  Status GetRunFile(ServerContext* ctx, const pb::RunFileRequest* req, grpc::ServerWriter<pb::FileChunk>* writer) override;

 private:
  // ---- The caller ----

  void authenticate(const ServerContext* ctx) const;

  /// The caller's session ("" without one); NOT_FOUND for one that was released.
  std::string session(const ServerContext* ctx);

  // ---- Paths ----

  /// The canonical path of a file the request names, when it lies inside a --data folder.
  std::string confine(const std::string& path, const std::string& what) const;

  void check_meshes(const Model& m, const char* call) const;

  void check_scene_paths(const Scene& scene, const char* call) const;

  // ---- Ids ----

  std::shared_ptr<ModelEntry> find_model(const std::string& id, const char* call);

  /// A world the caller may see: its own, or a shared one.
  std::shared_ptr<WorldEntry> find_world(const std::string& id, const char* call, const std::string& me);

  static void check_open(const WorldEntry& w, const char* call);

  static void check_controller(const WorldEntry& w, const std::string& me, const char* call);

  void check_model_room(const char* call);

  void check_world_room();

  [[noreturn]] void world_limit() const {
    fail(StatusCode::RESOURCE_EXHAUSTED, "CreateWorld: the server holds " + std::to_string(options_.max_worlds) +
                                             " worlds, its limit (--max-worlds); close one with CloseWorld");
  }

  // ---- Worlds ----

  static sim::ObjectSpec object_spec(const pb::ObjectSpec& o, int index);

  void describe_world(const WorldEntry& w, const char* role, pb::WorldDescription* out) const;

  static void fill_state(const WorldEntry& w, pb::WorldState* out);

  StepInput step_input(const WorldEntry& w, const pb::StepRequest& req) const;

  /// Steps the world n times (world mutex held); stops at a step boundary when the call is
  /// cancelled or the server shuts down.
  void run_steps(WorldEntry& w, const StepInput& in, std::int64_t n, ServerContext* ctx);

  static void publish(WorldEntry& w);

  /// Hands the state to the watchers whose k-th step this is.
  static void notify(WorldEntry& w);

  /// A lockstep round: the input waits until every controller has sent one, then the last to
  /// arrive steps the world for all of them.
  void lockstep(WorldEntry& w, const std::string& me, const StepInput& input, std::int64_t n, ServerContext* ctx,
                std::unique_lock<std::mutex>& lock);

  void complete_round(WorldEntry& w, ServerContext* ctx);

  /// The frame of a world as it stands: the robot at Bullet's coordinates, the objects.
  static render::Frame world_frame(const WorldEntry& w);

  const Options options_;
  Registry& reg_;
  Compute& compute_;
  RenderThread& renderer_;
  std::atomic<bool>& stopping_;
  std::vector<fs::path> data_dirs_;
  std::string work_dir_;
  LoadOptions load_;
};

}  // namespace klimt::server
