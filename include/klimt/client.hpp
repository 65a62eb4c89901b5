// A C++ client of `klimt serve` (include/klimt/server.hpp, proto/klimt/v1/klimt.proto): the same
// calls as the library, answered by a server process that holds the models and worlds.
//
//   klimt::Client client("127.0.0.1:50051");            // token: when the server wants one
//   klimt::RemoteModel ur5 = client.load_model("robots/ur5_dh.yaml");  // inside its --data
//   std::vector<Eigen::Isometry3d> X = client.fk(ur5, ur5.q_initial, {"tool0"});
//   klimt::RemoteWorld world = client.create_world(ur5);
//   klimt::RemoteState s = client.step(world, 100, Eigen::VectorXd::Zero(ur5.nv));
//   client.close_world(world);
//
// The client opens a session (Connect) when it is made: the server keeps the client's worlds
// and models while the session lives and releases them after its grace period once the client
// is gone. Every failed call throws klimt::ClientError with the gRPC status and the server's
// message (which names the field or id). One Client may be used from several threads.
// No gRPC type appears here.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "klimt/error.hpp"
#include "klimt/ik.hpp"
#include "klimt/render.hpp"

namespace klimt {

/// A failed call: `code` is the gRPC status code (grpc::StatusCode: 3 INVALID_ARGUMENT, 5
/// NOT_FOUND, 7 PERMISSION_DENIED, 8 RESOURCE_EXHAUSTED, 16 UNAUTHENTICATED, ...), what() is
/// "CODE_NAME: the server's message".
class ClientError : public Error {
 public:
  ClientError(int code, const std::string& message);
  int code;
};

/// A model the server holds.
struct RemoteModel {
  std::string id, name, source;
  int nq = 0, nv = 0, nq_all = 0;
  std::vector<std::string> joint_names, link_names, frame_names;
  Eigen::VectorXd lower, upper, q_initial;
};

/// A world the server holds.
struct RemoteWorld {
  std::string id;
  RemoteModel model;
  double dt = 0;
  std::vector<std::string> object_names;
  bool from_scene = false;
  std::string role;  ///< "controller" or "observer"
};

/// The state of a world after its last step.
struct RemoteState {
  long steps = 0;
  double t = 0;
  Eigen::VectorXd q, v, q_all, tau;
  std::vector<std::string> object_names;
  std::vector<Eigen::Isometry3d> object_poses;
  double energy = 0;
  long sequence = 0;  ///< watch(): 0, 1, 2, ... (a gap: states were dropped)
};

struct RemoteContact {
  std::string body_a, body_b;
  Eigen::Vector3d point = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
  double normal_force = 0;
};

/// A sampled trajectory (Plan).
struct RemotePlan {
  double duration = 0;
  std::vector<double> t;
  Eigen::MatrixXd q, v, a;  ///< one row per sample
};

struct WorldSettings {
  double dt = 0;                 ///< 0: 0.001 s
  std::string integrator;        ///< "euler" or "rk4"; empty: euler
  bool ground = true;
  std::string controller;        ///< "computed-torque" (default), "pd", "passive"
  bool shared = false;           ///< other clients may observe it
  int lockstep_controllers = 0;  ///< > 1: a lockstep world (shared)
};

struct RenderSettings {
  int width = 640, height = 480;
  bool png = false;              ///< false: raw RGB
  std::optional<render::Camera> camera;  ///< none: framed automatically
};

/// The outcome of run_scene.
struct RemoteRun {
  std::string run_id;  ///< for run_file
  std::string report_json, output_dir;
  std::vector<std::string> files;
  double duration = 0, wall_time = 0;
};

struct RunSceneSettings {
  std::optional<bool> video, plots, keyframes, replay;
  std::optional<int> width, height;
};

class Client {
 public:
  struct Options {
    std::string token;                  ///< sent as `authorization: Bearer TOKEN` when not empty
    int max_message_mb = 64;            ///< largest message this client sends or takes
    bool session = true;                ///< open a session (Connect) at construction
    double timeout = 600;               ///< seconds, per call
  };
  /// Connects to "HOST:PORT" or "unix:PATH" and opens a session. Throws ClientError when the
  /// server cannot be reached within `connect_timeout` seconds or refuses the token.
  explicit Client(const std::string& address, const std::string& token = "");
  Client(const std::string& address, const Options& options, double connect_timeout = 10);
  ~Client();  ///< ends the session (the server releases its worlds after the grace period)
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const std::string& session_id() const;

  // Models
  RemoteModel load_model(const std::string& path);
  RemoteModel load_model_content(const std::string& text, const std::string& format, const std::string& source_name = "");
  RemoteModel model_info(const std::string& model_id);
  void close_model(const RemoteModel& model);
  /// Poses of `frames` (empty: every link, then every end effector) at q.
  std::vector<Eigen::Isometry3d> fk(const RemoteModel& model, const Eigen::VectorXd& q,
                                    const std::vector<std::string>& frames = {});
  Eigen::MatrixXd jacobian(const RemoteModel& model, const Eigen::VectorXd& q, const std::string& frame, bool local = false);
  IkResult ik(const RemoteModel& model, const std::string& frame, const Eigen::Isometry3d& target,
              const Eigen::VectorXd& seed = {}, const IkOptions& options = {}, bool position_only = false);
  std::vector<IkResult> ik_many(const RemoteModel& model, const std::string& frame,
                                const std::vector<Eigen::Isometry3d>& targets, bool warm_start = false,
                                const IkOptions& options = {});
  /// Plans a program (YAML text) and samples it at `sample_rate` Hz.
  RemotePlan plan(const RemoteModel& model, const std::string& program, const Eigen::VectorXd& q_start = {},
                  double sample_rate = 100);

  // Worlds
  RemoteWorld create_world(const RemoteModel& model, const WorldSettings& settings = {});
  RemoteWorld create_world_from_scene(const std::string& scene_path, const WorldSettings& settings = {});
  RemoteWorld join_world(const std::string& world_id, bool as_controller);
  RemoteState set_state(const RemoteWorld& world, const Eigen::VectorXd& q, const Eigen::VectorXd& v = {});
  /// n steps with torques (nv) held for them; `joints` (lockstep): the coordinates this
  /// client's input sets.
  RemoteState step(const RemoteWorld& world, long n, const Eigen::VectorXd& tau, const std::vector<int>& joints = {});
  /// n steps of the built-in controller towards q_ref (nq).
  RemoteState step_to(const RemoteWorld& world, long n, const Eigen::VectorXd& q_ref, const std::vector<int>& joints = {});
  /// n steps along a scene world's planned program.
  RemoteState step_program(const RemoteWorld& world, long n);
  RemoteState get_state(const RemoteWorld& world);
  std::vector<RemoteContact> contacts(const RemoteWorld& world);
  void close_world(const RemoteWorld& world);
  /// Calls `on_state` with the state every `every`-th step until it returns false, the world is
  /// closed or the server stops. Blocks.
  void watch(const RemoteWorld& world, int every, const std::function<bool(const RemoteState&)>& on_state,
             bool initial = false);

  // Pictures and scene runs
  /// A picture of a model at q (empty: q_initial) or of a world. PNG bytes come back decoded.
  render::Image render(const RemoteModel& model, const Eigen::VectorXd& q = {}, const RenderSettings& settings = {});
  render::Image render(const RemoteWorld& world, const RenderSettings& settings = {});
  /// The same, the bytes as they came (PNG or RGB).
  std::string render_bytes(const RemoteWorld& world, const RenderSettings& settings = {});
  /// Runs a scene file (inside the server's --data); `progress` gets (simulated s, total s).
  RemoteRun run_scene(const std::string& scene_path, const RunSceneSettings& settings = {},
                      const std::function<void(double, double)>& progress = {});
  /// The bytes of a file a run wrote (one of RemoteRun::files: "trajectory.csv", "video.mp4", ...).
  std::string run_file(const std::string& run_id, const std::string& name);

  /// Counters of the server: worlds, models, sessions.
  struct Status {
    int worlds = 0, models = 0, sessions = 0;
  };
  Status server_status();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace klimt
