// The pieces of the gRPC service (src/server): what the server holds (sessions, models, worlds),
// errors as gRPC statuses, and conversions between protobuf fields and Eigen.
//
// Locking: Registry::mutex guards the maps only (held for lookups, never while computing).
// Each world has its own mutex: calls on one world are serialised, calls on different worlds
// run at the same time, at most `compute_threads` of them computing at once (Compute).
#pragma once

#include <grpcpp/grpcpp.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <semaphore>
#include <set>
#include <string>
#include <vector>

#include "klimt/model.hpp"
#include "klimt/render.hpp"
#include "klimt/scene.hpp"
#include "klimt/server.hpp"
#include "klimt/sim.hpp"
#include "klimt/v1/klimt.grpc.pb.h"
#include "run/stages.hpp"

namespace klimt::server {

namespace pb = klimt::v1;
using Clock = std::chrono::steady_clock;

/// A request the server refuses: becomes the call's status (service.cpp, guarded()).
struct RpcError {
  grpc::StatusCode code;
  std::string message;
};
[[noreturn]] void fail(grpc::StatusCode code, const std::string& message);
[[noreturn]] inline void invalid(const std::string& message) { fail(grpc::StatusCode::INVALID_ARGUMENT, message); }

// ---- Conversions (convert.cpp); `what` names the call and field in messages ("Fk: q") ----

Eigen::VectorXd to_vector(const google::protobuf::RepeatedField<double>& values, int size, const std::string& what,
                          const std::string& expected);
void put(google::protobuf::RepeatedField<double>* out, const Eigen::Ref<const Eigen::VectorXd>& v);
void put_pose(google::protobuf::RepeatedField<double>* out, const Eigen::Isometry3d& X);
/// 16 doubles row by row, finite, bottom row 0 0 0 1, a rotation in the top left.
Eigen::Isometry3d to_pose(const google::protobuf::RepeatedField<double>& values, const std::string& what);
Eigen::Vector3d to_vector3(const google::protobuf::RepeatedField<double>& values, const std::string& what,
                           const Eigen::Vector3d& fallback);
void describe(const Model& model, pb::ModelDescription* out);

// ---- What the server holds ----

struct ModelEntry {
  std::string id;
  std::string owner;  ///< session id ("" for calls without one)
  std::shared_ptr<const Model> model;
};

/// A scene world's pieces, kept together: the Simulation refers to the plan and the world to the
/// assembly's model.
struct SceneBundle {
  Scene scene;
  Assembly assembly;
  ScenePlan plan;
  run::SimulationSetup setup;
};

/// One state a watcher is sent.
struct Watcher {
  int every = 1;
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<pb::WorldState> queue;
  std::int64_t sequence = 0;
  bool ended = false;
  static constexpr std::size_t kCapacity = 4096;  ///< a slow watcher then loses the oldest
};

/// The input of one controller for one lockstep round.
struct StepInput {
  enum class Kind { Torque, Target, Program } kind = Kind::Torque;
  Eigen::VectorXd values, velocities;  ///< torques (nv) or q_ref (nq) with v_ref (nv)
  std::vector<int> joints;             ///< the coordinates it sets; empty: all
};

struct WorldEntry {
  std::string id;
  std::string owner;
  bool shared = false;
  int lockstep = 0;                  ///< controllers a round waits for (0: none)
  std::set<std::string> controllers;  ///< sessions that may change it
  std::shared_ptr<ModelEntry> model;
  std::shared_ptr<SceneBundle> scene;  ///< worlds made from scenes
  std::string scene_model_id;         ///< the scene's assembly, registered as a model
  std::unique_ptr<sim::World> own_world;
  sim::World* world = nullptr;       ///< own_world or the scene's
  std::unique_ptr<sim::Controller> controller;
  Eigen::VectorXd tau;               ///< torques of the last step

  std::mutex mutex;                  ///< serialises the calls on this world
  std::condition_variable round_cv;  ///< lockstep rounds (with `mutex`)
  std::map<std::string, StepInput> round_inputs;
  std::int64_t round_n = 0;
  std::uint64_t round_generation = 0;
  pb::WorldState round_result;
  std::optional<RpcError> round_error;
  bool closed = false;

  /// The state at the last step boundary a Step published (every kSnapshotSteps steps and at its
  /// end): what GetState answers while a long Step holds `mutex`.
  std::mutex snapshot_mutex;
  pb::WorldState snapshot;
  static constexpr long kSnapshotSteps = 1024;

  std::mutex watch_mutex;
  std::vector<std::shared_ptr<Watcher>> watchers;
  std::atomic<int> watcher_count{0};  ///< stepping looks here before it takes watch_mutex
};

struct SessionEntry {
  std::string id;
  int connections = 0;  ///< open Connect streams
  Clock::time_point disconnected_at;
};

struct Registry {
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<ModelEntry>> models;
  std::map<std::string, std::shared_ptr<WorldEntry>> worlds;
  std::map<std::string, SessionEntry> sessions;
  std::uint64_t counter = 0;

  /// A new id "PREFIX-N-RANDOM" (hard to guess, easy to read).
  std::string new_id(const char* prefix);
  /// Closes the world: watchers end, lockstep waiters return; the entry goes when its last call
  /// ends. Call without holding world->mutex.
  static void close(WorldEntry& world);
  /// Releases the sessions whose grace period is over with their worlds and models; returns how
  /// many sessions went.
  int release_expired(std::chrono::milliseconds grace);
  /// Everything (shutdown).
  void release_all();
};

/// At most N calls compute at the same time (the cores); the others wait for a slot.
class Compute {
 public:
  explicit Compute(int n) : slots_(n) {}
  struct Slot {
    explicit Slot(Compute& c) : c(c) { c.slots_.acquire(); }
    ~Slot() { c.slots_.release(); }
    Compute& c;
  };

 private:
  std::counting_semaphore<1024> slots_;
};

/// Renders on one thread of its own (an OSMesa context belongs to the thread that made it).
class RenderThread {
 public:
  RenderThread();
  ~RenderThread();
  render::Image render(const render::Frame& frame, const render::Camera& camera, int width, int height);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::unique_ptr<grpc::Service> make_service(const Options& options, Registry& registry, Compute& compute,
                                            RenderThread& renderer, std::atomic<bool>& stopping);

}  // namespace klimt::server
