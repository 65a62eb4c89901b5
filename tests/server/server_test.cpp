// The gRPC server (issue 16) through the C++ client against the library in this process: the
// numbers must be identical, not close. Each suite starts its own `klimt serve` (server_process.hpp).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "klimt/client.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/render.hpp"
#include "klimt/scene.hpp"
#include "klimt/sim.hpp"
#include "klimt/trajectory.hpp"
#include "run/stages.hpp"
#include "server_process.hpp"

namespace klimt {
namespace {

using test::ServerProcess;

const std::string kSource = KLIMT_SOURCE_DIR;
const std::string kUr5 = "robots/ur5_dh.yaml";      // relative to the first --data folder (assets)
const std::string kPanda = "robots/panda_dh.yaml";
const std::string kArm = "robots/industrial6.yaml";  // with masses: for the worlds

Model local_model(const std::string& relative) { return compile(load_robot(kSource + "/assets/" + relative)); }

std::vector<std::string> data_args() {
  return {"--data", kSource + "/assets", "--data", kSource + "/scenes", "--data", kSource + "/tests/server/data"};
}

Eigen::VectorXd random_q(const Model& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  Eigen::VectorXd q(m.nq);
  for (int i = 0; i < m.nq; ++i) q[i] = u(rng);
  return q;
}

/// The status code of what `f` throws (0 when it throws nothing).
template <class F>
int code_of(F&& f, std::string* message = nullptr) {
  try {
    f();
  } catch (const ClientError& e) {
    if (message) *message = e.what();
    return e.code;
  }
  return 0;
}

constexpr int kInvalidArgument = 3, kNotFound = 5, kPermissionDenied = 7, kResourceExhausted = 8,
              kFailedPrecondition = 9, kUnauthenticated = 16;

// One server for the calls; released worlds after 300 ms.
class Server : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::vector<std::string> args = data_args();
    args.insert(args.end(), {"--grace-ms", "300", "--max-worlds", "200"});
    server_ = new ServerProcess(args);
  }
  static void TearDownTestSuite() {
    EXPECT_EQ(server_->stop(), 0) << "klimt serve did not exit 0 on SIGTERM";
    delete server_;
    server_ = nullptr;
  }
  static ServerProcess* server_;
};
ServerProcess* Server::server_ = nullptr;

TEST_F(Server, ModelInfoFkAndJacobianAreTheLibrarys) {
  Client client(server_->address());
  for (const std::string& path : {kUr5, kPanda}) {
    const Model m = local_model(path);
    const RemoteModel r = client.load_model(path);
    EXPECT_EQ(r.name, m.name);
    EXPECT_EQ(r.nq, m.nq);
    EXPECT_EQ(r.nv, m.nv);
    ASSERT_EQ(r.link_names.size(), m.bodies.size());
    for (size_t b = 0; b < m.bodies.size(); ++b) EXPECT_EQ(r.link_names[b], m.bodies[b].name);
    EXPECT_EQ(r.q_initial, m.q_initial);
    EXPECT_EQ(client.model_info(r.id).nq, m.nq);
    std::mt19937 rng(7);
    Data d(m);
    for (int k = 0; k < 20; ++k) {
      const Eigen::VectorXd q = random_q(m, rng);
      fk(m, d, q);
      const std::vector<Eigen::Isometry3d> poses = client.fk(r, q);
      ASSERT_EQ(poses.size(), m.bodies.size() + m.frames.size());
      for (size_t b = 0; b < m.bodies.size(); ++b) EXPECT_EQ(poses[b].matrix(), d.X_WB[b].matrix()) << m.bodies[b].name;
      for (size_t f = 0; f < m.frames.size(); ++f)
        EXPECT_EQ(poses[m.bodies.size() + f].matrix(), d.X_WF[f].matrix()) << m.frames[f].name;
      const std::string tcp = m.frames.empty() ? m.bodies.back().name : m.frames[0].name;
      Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, m.nv);
      jacobian(m, d, require_frame(m, tcp), Expressed::World, J);
      EXPECT_EQ(client.jacobian(r, q, tcp), Eigen::MatrixXd(J));
      jacobian(m, d, require_frame(m, tcp), Expressed::Local, J);
      EXPECT_EQ(client.jacobian(r, q, tcp, true), Eigen::MatrixXd(J));
    }
  }
}

TEST_F(Server, LoadsAModelFromItsBytes) {
  Client client(server_->address());
  std::ifstream in(kSource + "/assets/" + kUr5);
  std::stringstream text;
  text << in.rdbuf();
  const RemoteModel r = client.load_model_content(text.str(), "yaml", "ur5_dh.yaml");
  const Model m = local_model(kUr5);
  Data d(m);
  const Eigen::VectorXd q = Eigen::VectorXd::LinSpaced(m.nq, -0.5, 0.7);
  fk(m, d, q);
  EXPECT_EQ(client.fk(r, q, {"tool0"})[0].matrix(), d.X_WF[0].matrix());
}

TEST_F(Server, IkSingleAndBatchAreTheLibrarys) {
  Client client(server_->address());
  const Model m = local_model(kUr5);
  const RemoteModel r = client.load_model(kUr5);
  const FrameId tool = require_frame(m, "tool0");
  std::mt19937 rng(11);
  Data d(m);
  IkOptions o;
  o.time_budget = 2;  // no solve here runs out of time: the result depends on nothing but the input
  std::vector<Eigen::Isometry3d> targets;
  for (int k = 0; k < 8; ++k) {
    fk(m, d, random_q(m, rng));
    targets.push_back(frame_pose(d, tool));
  }
  IkSolver solver(m);
  std::vector<IkResult> expected;
  for (const auto& X : targets) {
    IkTarget t;
    t.frame = tool;
    t.X_WT = X;
    expected.push_back(solver.solve({t}, m.q_initial, o));
  }
  for (size_t k = 0; k < targets.size(); ++k) {
    const IkResult got = client.ik(r, "tool0", targets[k], m.q_initial, o);
    EXPECT_TRUE(got.success) << got.reason;
    EXPECT_EQ(got.q, expected[k].q);
    EXPECT_EQ(got.iterations, expected[k].iterations);
    EXPECT_EQ(got.pos_error, expected[k].pos_error);
  }
  const std::vector<IkResult> batch = client.ik_many(r, "tool0", targets, false, o);
  ASSERT_EQ(batch.size(), targets.size());
  for (size_t k = 0; k < targets.size(); ++k) EXPECT_EQ(batch[k].q, expected[k].q);
}

TEST_F(Server, PlanIsTheLibrarys) {
  Client client(server_->address());
  const Model m = local_model(kUr5);
  const RemoteModel r = client.load_model(kUr5);
  const std::string program = "- ptp: {to: [0.3, -1.0, 1.0, 0, 0.2, 0], speed: 0.5}\n- wait: 0.1\n"
                              "- ptp: {to: [0, -1.2, 1.2, 0, 0, 0], speed: 0.8}\n";
  const RemotePlan p = client.plan(r, program, m.q_initial, 50);
  const Trajectory t = plan(m, read_program(program, "<program>", m), m.q_initial);
  EXPECT_EQ(p.duration, t.duration());
  ASSERT_GT(p.t.size(), 10u);
  EXPECT_EQ(p.t.back(), t.duration());
  Eigen::VectorXd q(m.nq), v(m.nv), a(m.nv);
  for (size_t k = 0; k < p.t.size(); ++k) {
    t.sample(p.t[k], q, v, a);
    EXPECT_EQ(Eigen::VectorXd(p.q.row(static_cast<Eigen::Index>(k)).transpose()), q);
    EXPECT_EQ(Eigen::VectorXd(p.v.row(static_cast<Eigen::Index>(k)).transpose()), v);
  }
}

/// In-process: what the server does for Step with torques, then with controller targets.
struct LocalWorld {
  explicit LocalWorld(const Model& m) : m(m), world(m), controller(m, sim::ControllerOptions{}) {
    world.set_state(m.q_initial, Eigen::VectorXd::Zero(m.nv));
  }
  void torques(long n, const Eigen::VectorXd& tau) {
    world.set_torque(tau);
    for (long k = 0; k < n; ++k) world.step();
  }
  void targets(long n, const Eigen::VectorXd& q_ref) {
    Eigen::VectorXd tau(m.nv), zero = Eigen::VectorXd::Zero(m.nv);
    Eigen::VectorXi sat(m.nv);
    for (long k = 0; k < n; ++k) {
      controller.compute(world.q(), world.v(), q_ref, zero, zero, tau, sat);
      world.set_torque(tau);
      world.step();
    }
  }
  const Model& m;
  sim::World world;
  sim::Controller controller;
};

TEST_F(Server, WorldStepsAreTheLibrarys) {
  Client client(server_->address());
  const Model m = local_model(kArm);
  const RemoteModel r = client.load_model(kArm);
  const RemoteWorld w = client.create_world(r);
  LocalWorld local(m);
  const Eigen::VectorXd tau = Eigen::VectorXd::LinSpaced(m.nv, 0.01, 0.06);
  RemoteState s = client.step(w, 100, tau);
  local.torques(100, tau);
  EXPECT_EQ(s.steps, 100);
  EXPECT_EQ(s.q, local.world.q());
  EXPECT_EQ(s.v, local.world.v());
  const Eigen::VectorXd q_ref = Eigen::VectorXd::LinSpaced(m.nq, 0.2, -0.3);
  s = client.step_to(w, 250, q_ref);
  local.targets(250, q_ref);
  EXPECT_EQ(s.q, local.world.q());
  EXPECT_EQ(s.q_all, local.world.q_all());
  EXPECT_EQ(client.get_state(w).q, local.world.q());
  const Eigen::VectorXd q1 = Eigen::VectorXd::LinSpaced(m.nq, 0.1, 0.6);
  s = client.set_state(w, q1, Eigen::VectorXd::Zero(m.nv));
  local.world.set_state(q1, Eigen::VectorXd::Zero(m.nv));
  EXPECT_EQ(s.q, local.world.q());
  EXPECT_EQ(client.contacts(w).size(), local.world.contacts().size());
  client.close_world(w);
  EXPECT_EQ(code_of([&] { client.get_state(w); }), kNotFound);
}

TEST_F(Server, RenderIsTheLibrarys) {
  Client client(server_->address());
  const Model m = local_model(kPanda);
  const RemoteModel r = client.load_model(kPanda);
  const Eigen::VectorXd q = Eigen::VectorXd::LinSpaced(m.nq, 0.1, 0.4);
  Data d(m);
  fk(m, d, q);
  const render::Frame frame = render::build_frame(m, d);
  render::Renderer renderer(160, 120);
  const render::Image expected = renderer.render(frame, render::auto_frame(frame, 160.0 / 120));
  RenderSettings rs;
  rs.width = 160;
  rs.height = 120;
  const render::Image got = client.render(r, q, rs);
  ASSERT_EQ(got.width, 160);
  ASSERT_EQ(got.height, 120);
  EXPECT_TRUE(got.pixels == expected.pixels) << "max difference "
                                             << render::compare_images(got, expected).max_abs;
  // A world's picture as PNG: the same pixels after decoding.
  const RemoteWorld w = client.create_world(r);
  const render::Image raw = client.render(w, rs);
  rs.png = true;
  const std::string png = client.render_bytes(w, rs);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const std::string path = (server_->dir() / "world.png").string();
  std::ofstream(path, std::ios::binary) << png;
  EXPECT_TRUE(render::read_png(path).pixels == raw.pixels);
  client.close_world(w);
}

TEST_F(Server, SceneWorldAndSceneRun) {
  Client client(server_->address());
  const std::string scene = kSource + "/tests/server/data/short.yaml";
  const RemoteWorld w = client.create_world_from_scene(scene);
  EXPECT_TRUE(w.from_scene);
  ASSERT_EQ(w.object_names.size(), 1u);
  const RemoteState s = client.step_program(w, 200);
  EXPECT_EQ(s.steps, 200);
  // The same in this process: the scene's stages.
  const Scene sc = read_scene(scene);
  const Assembly a = assemble(sc);
  const ScenePlan p = plan_scene(sc, a);
  run::SimulationSetup setup = run::build_simulation(sc, a, p, object_start_poses(sc, a));
  for (int k = 0; k < 200; ++k) setup.simulation->step();
  EXPECT_EQ(s.q, setup.world->q());
  ASSERT_EQ(s.object_poses.size(), 1u);
  EXPECT_EQ(s.object_poses[0].matrix(), setup.world->object_pose(0).matrix());
  client.close_world(w);

  // A whole run: the report against one made here.
  RunSceneSettings rs;
  rs.video = false;
  rs.plots = false;
  int progress = 0;
  const RemoteRun run = client.run_scene(scene, rs, [&](double, double) { ++progress; });
  RunOptions ro;
  ro.output_dir = (server_->dir() / "local_run").string();
  ro.video = false;
  ro.plots = false;
  const RunResult local = run_scene(sc, ro);
  EXPECT_EQ(run.duration, local.duration);
  std::ifstream a_csv(run.output_dir + "/trajectory.csv"), b_csv(local.output_dir + "/trajectory.csv");
  std::stringstream sa, sb;
  sa << a_csv.rdbuf();
  sb << b_csv.rdbuf();
  EXPECT_GT(sa.str().size(), 100u);
  EXPECT_EQ(sa.str(), sb.str());
  // The run's files over the wire: the same bytes as on the server's disk; names that leave the
  // run's folder, unknown runs and unknown files refused.
  EXPECT_FALSE(run.run_id.empty());
  EXPECT_EQ(client.run_file(run.run_id, "trajectory.csv"), sa.str());
  std::ifstream report(run.output_dir + "/report.json");
  std::stringstream sr;
  sr << report.rdbuf();
  EXPECT_EQ(client.run_file(run.run_id, "report.json"), sr.str());
  std::string msg;
  EXPECT_EQ(code_of([&] { client.run_file(run.run_id, "../" + run.run_id + "/trajectory.csv"); }, &msg), kInvalidArgument);
  EXPECT_NE(msg.find("leaves the run's folder"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { client.run_file(run.run_id, "/etc/passwd"); }, &msg), kInvalidArgument);
  EXPECT_EQ(code_of([&] { client.run_file("../runs", "trajectory.csv"); }, &msg), kInvalidArgument);
  EXPECT_EQ(code_of([&] { client.run_file("no-such-run", "trajectory.csv"); }, &msg), kNotFound);
  EXPECT_NE(msg.find("no run 'no-such-run'"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { client.run_file(run.run_id, "video.mp4"); }, &msg), kNotFound);  // no video asked for
}

TEST_F(Server, BadRequestsNameTheFieldOrIdAndTheServerGoesOn) {
  Client client(server_->address());
  const RemoteModel r = client.load_model(kArm);
  std::string msg;
  EXPECT_EQ(code_of([&] { client.fk(r, Eigen::VectorXd::Zero(5)); }, &msg), kInvalidArgument);
  EXPECT_NE(msg.find("Fk: q has 5 entries"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { client.fk(r, r.q_initial, {"no_such_link"}); }, &msg), kInvalidArgument);
  EXPECT_NE(msg.find("no_such_link"), std::string::npos) << msg;
  RemoteModel ghost = r;
  ghost.id = "m-0-ghost";
  EXPECT_EQ(code_of([&] { client.fk(ghost, r.q_initial); }, &msg), kNotFound);
  EXPECT_NE(msg.find("m-0-ghost"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { client.load_model("/etc/passwd"); }, &msg), kPermissionDenied);
  EXPECT_NE(msg.find("outside"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { client.load_model("../CMakeLists.txt"); }), kPermissionDenied);
  EXPECT_EQ(code_of([&] { client.load_model("robots/../../README.md"); }), kPermissionDenied);
  EXPECT_EQ(code_of([&] { client.create_world_from_scene("/etc/hostname"); }), kPermissionDenied);
  EXPECT_EQ(code_of([&] { client.load_model("robots/no_such_robot.yaml"); }), kInvalidArgument);
  EXPECT_EQ(code_of([&] { client.plan(r, "- ptp: {to: [1, 2]}\n"); }), kInvalidArgument);
  const RemoteWorld w = client.create_world(r);
  EXPECT_EQ(code_of([&] { client.step(w, 0, Eigen::VectorXd::Zero(r.nv)); }, &msg), kInvalidArgument);
  EXPECT_NE(msg.find("n is 0"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { client.step(w, 1, Eigen::VectorXd::Zero(2)); }, &msg), kInvalidArgument);
  EXPECT_NE(msg.find("torques"), std::string::npos) << msg;
  EXPECT_EQ(code_of([&] { client.step_program(w, 1); }), kFailedPrecondition);
  // Another client neither sees a private world nor steps a shared one it does not control.
  Client other(server_->address());
  EXPECT_EQ(code_of([&] { other.get_state(w); }), kNotFound);
  WorldSettings shared;
  shared.shared = true;
  const RemoteWorld ws = client.create_world(r, shared);
  EXPECT_EQ(other.get_state(ws).steps, 0);
  EXPECT_EQ(code_of([&] { other.step(ws, 1, Eigen::VectorXd::Zero(r.nv)); }), kPermissionDenied);
  EXPECT_EQ(code_of([&] { other.join_world(ws.id, true); }), kFailedPrecondition);
  EXPECT_EQ(code_of([&] { other.close_model(r); }), kPermissionDenied);
  EXPECT_EQ(code_of([&] { other.close_world(ws); }), kPermissionDenied);
  EXPECT_EQ(client.step(w, 3, Eigen::VectorXd::Zero(r.nv)).steps, 3);
  client.close_world(w);
  client.close_world(ws);
}

TEST_F(Server, MalformedBytesOnThePortAreRefused) {
  Client client(server_->address());
  const RemoteModel r = client.load_model(kArm);
  for (const std::string& garbage : {std::string("GET / HTTP/1.1\r\nHost: x\r\n\r\n"), std::string(4096, '\xff'),
                                    std::string("PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n") + std::string(64, '\x07')}) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(server_->port()));
    inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
    ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    ASSERT_EQ(send(fd, garbage.data(), garbage.size(), MSG_NOSIGNAL), static_cast<ssize_t>(garbage.size()));
    // The server answers (an HTTP/2 GOAWAY or an HTTP/1 error) and closes: read until it does.
    timeval tv{10, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[1024];
    while (recv(fd, buf, sizeof buf, 0) > 0) {
    }
    close(fd);
    EXPECT_EQ(client.fk(r, r.q_initial, {"link6"}).size(), 1u);
  }
}

// 16 clients step their own worlds while 4 observers watch a 17th, shared one: every result as
// in a sequential run in this process.
TEST_F(Server, ConcurrentClientsAndObserversMatchASequentialRun) {
  const Model m = local_model(kArm);
  constexpr int kClients = 16, kObservers = 4, kRounds = 10, kSteps = 20, kEvery = 10;
  auto torque = [&](int c, int round) { return Eigen::VectorXd::Constant(m.nv, 0.002 * (c + 1) - 0.001 * round); };

  Client owner(server_->address());
  const RemoteModel r = owner.load_model(kArm);
  WorldSettings shared;
  shared.shared = true;
  const RemoteWorld watched = owner.create_world(r, shared);

  std::vector<Eigen::VectorXd> final_q(kClients);
  std::vector<std::vector<RemoteState>> seen(kObservers);
  std::atomic<int> watching{0};
  std::vector<std::thread> threads;
  for (int o = 0; o < kObservers; ++o)
    threads.emplace_back([&, o] {
      Client c(server_->address());
      c.join_world(watched.id, false);
      // initial: the present state first, so that the test knows the watch is registered.
      c.watch(
          watched, kEvery,
          [&](const RemoteState& s) {
            seen[o].push_back(s);
            if (s.sequence == 0) ++watching;
            return s.steps < kRounds * kSteps;
          },
          true);
    });
  for (int i = 0; i < kClients; ++i)
    threads.emplace_back([&, i] {
      Client c(server_->address());
      const RemoteWorld w = c.create_world(r);
      RemoteState s;
      for (int round = 0; round < kRounds; ++round) s = c.step(w, kSteps, torque(i, round));
      final_q[i] = s.q;
      c.close_world(w);
    });
  // Every watcher has its first state, so it is registered: only then does the world step.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (watching < kObservers && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const bool all_watching = watching == kObservers;
  if (all_watching)
    for (int round = 0; round < kRounds; ++round) owner.step(watched, kSteps, torque(99, round));
  else
    owner.close_world(watched);  // ends the watches
  for (auto& t : threads) t.join();
  ASSERT_TRUE(all_watching) << watching << " of " << kObservers << " watches started";

  for (int i = 0; i < kClients; ++i) {
    LocalWorld local(m);
    for (int round = 0; round < kRounds; ++round) local.torques(kSteps, torque(i, round));
    EXPECT_EQ(final_q[i], local.world.q()) << "client " << i;
  }
  LocalWorld local(m);
  std::vector<Eigen::VectorXd> expected = {local.world.q()};
  for (int round = 0; round < kRounds; ++round)
    for (int k = 0; k < kSteps; ++k) {
      local.torques(1, torque(99, round));
      if (local.world.steps() % kEvery == 0) expected.push_back(local.world.q());
    }
  for (int o = 0; o < kObservers; ++o) {
    ASSERT_EQ(seen[o].size(), expected.size()) << "observer " << o;
    for (size_t k = 0; k < expected.size(); ++k) {
      EXPECT_EQ(seen[o][k].sequence, static_cast<long>(k));
      EXPECT_EQ(seen[o][k].steps, static_cast<long>(k * kEvery));
      EXPECT_EQ(seen[o][k].q, expected[k]) << "observer " << o << " state " << k;
    }
  }
  owner.close_world(watched);
}

TEST_F(Server, LockstepWaitsForBothControllers) {
  const Model m = local_model(kArm);
  Client a(server_->address()), b(server_->address()), observer(server_->address());
  const RemoteModel r = a.load_model(kArm);
  WorldSettings ls;
  ls.shared = true;
  ls.lockstep_controllers = 2;
  const RemoteWorld w = a.create_world(r, ls);
  EXPECT_EQ(b.join_world(w.id, true).role, "controller");
  EXPECT_EQ(code_of([&] { observer.join_world(w.id, true); }), kResourceExhausted);
  const std::vector<int> joints_a = {0, 1, 2}, joints_b = {3, 4, 5};
  auto tau_a = [&](int k) { return Eigen::VectorXd::Constant(m.nv, 0.02 * (1 + k)); };
  auto tau_b = [&](int k) { return Eigen::VectorXd::Constant(m.nv, -0.01 * (1 + k)); };
  constexpr int kRounds = 5, kSteps = 10;
  std::vector<RemoteState> got_a(kRounds), got_b(kRounds);
  std::thread ta([&] {
    for (int k = 0; k < kRounds; ++k) got_a[k] = a.step(w, kSteps, tau_a(k), joints_a);
  });
  // Until b sends its input the world stands still.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(observer.get_state(w).steps, 0);
  std::thread tb([&] {
    for (int k = 0; k < kRounds; ++k) got_b[k] = b.step(w, kSteps, tau_b(k), joints_b);
  });
  ta.join();
  tb.join();
  LocalWorld local(m);
  for (int k = 0; k < kRounds; ++k) {
    Eigen::VectorXd tau(m.nv);
    tau << tau_a(k).head(3), tau_b(k).tail(3);
    local.torques(kSteps, tau);
    EXPECT_EQ(got_a[k].steps, (k + 1) * kSteps);
    EXPECT_EQ(got_a[k].q, local.world.q()) << "round " << k;
    EXPECT_EQ(got_b[k].q, got_a[k].q);
  }
  a.close_world(w);
}

// A lockstep controller that goes away: once its session's grace period is over (300 ms) the
// world no longer waits for it, and the round of the one left runs.
TEST_F(Server, LockstepGoesOnWhenAControllerLeaves) {
  Client a(server_->address());
  const RemoteModel r = a.load_model(kArm);
  WorldSettings ls;
  ls.shared = true;
  ls.lockstep_controllers = 2;
  const RemoteWorld w = a.create_world(r, ls);
  {
    Client b(server_->address());
    b.join_world(w.id, true);
  }  // b's session ends here
  const RemoteState s = a.step(w, 10, Eigen::VectorXd::Zero(r.nv));
  EXPECT_EQ(s.steps, 10);
  a.close_world(w);
}

TEST_F(Server, AClientKilledMidCallDisturbsNoOne) {
  Client me(server_->address());
  const int worlds_before = me.server_status().worlds;
  int out[2];
  ASSERT_EQ(pipe(out), 0);
  const pid_t child = fork();
  if (child == 0) {
    dup2(out[1], 1);
    close(out[0]);
    execl(KLIMT_STEPPING_CLIENT, KLIMT_STEPPING_CLIENT, server_->address().c_str(), kArm.c_str(), nullptr);
    _exit(127);
  }
  close(out[1]);
  std::string id;
  char ch;
  while (read(out[0], &ch, 1) == 1 && ch != '\n') id += ch;
  close(out[0]);
  ASSERT_FALSE(id.empty());
  RemoteWorld theirs;
  theirs.id = id;
  // Mid-call: its world has stepped, its Step is still running.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (me.get_state(theirs).steps == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GT(me.get_state(theirs).steps, 0);
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  // Others go on meanwhile: identical results to a run here.
  const Model m = local_model(kArm);
  const RemoteModel r = me.load_model(kArm);
  const RemoteWorld mine = me.create_world(r);
  LocalWorld local(m);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(m.nv, 0.05);
  EXPECT_EQ(me.step(mine, 300, tau).q, (local.torques(300, tau), local.world.q()));
  me.close_world(mine);
  // Its world goes once its session's grace period is over (300 ms here).
  while (me.server_status().worlds > worlds_before && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(me.server_status().worlds, worlds_before);
  EXPECT_EQ(code_of([&] { me.get_state(theirs); }), kNotFound);
}

// 1,000 create/step/close cycles leave the server's resident memory flat. Measured after 100
// cycles of warm-up, after 550 and after 1,100: a leak grows both halves alike, while malloc opening
// one more arena for a new gRPC thread (seen under load: one step of 7-10 MiB, once) grows one. So
// the smaller half must stay under 1 MiB (a leak of 2 kB a cycle fails it; a world is far more)
// and the whole under 16 MiB.
TEST_F(Server, ThousandWorldCyclesLeaveMemoryFlat) {
  Client client(server_->address());
  const RemoteModel r = client.load_model(kArm);
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(r.nv);
  auto cycle = [&] {
    const RemoteWorld w = client.create_world(r);
    client.step(w, 5, tau);
    client.close_world(w);
  };
  for (int i = 0; i < 100; ++i) cycle();
  const long before = server_->rss_kb();
  for (int i = 0; i < 450; ++i) cycle();
  const long middle = server_->rss_kb();
  for (int i = 0; i < 550; ++i) cycle();
  const long after = server_->rss_kb();
  ASSERT_GT(before, 0);
  std::printf("server RSS: %ld kB after 100 cycles, %ld after 550, %ld after 1,100 (%+ld, %+ld kB)\n", before, middle,
              after, middle - before, after - middle);
  EXPECT_LT(std::min(middle - before, after - middle), 1024) << "kB";
  EXPECT_LT(after - before, 16384) << "kB";
}

// A server with a token, a 1 MiB message limit and room for 2 worlds.
class ServerSafety : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string token_file = (std::filesystem::temp_directory_path() / ("klimt-token-" + std::to_string(getpid()))).string();
    std::ofstream(token_file) << "s3cret-token\n";
    std::vector<std::string> args = data_args();
    args.insert(args.end(), {"--token-file", token_file, "--max-message-mb", "1", "--max-worlds", "2"});
    server_ = new ServerProcess(args);
    std::filesystem::remove(token_file);
  }
  static void TearDownTestSuite() {
    EXPECT_EQ(server_->stop(), 0);
    delete server_;
  }
  static Client::Options with(const std::string& token) {
    Client::Options o;
    o.token = token;
    o.session = false;
    return o;
  }
  static ServerProcess* server_;
};
ServerProcess* ServerSafety::server_ = nullptr;

TEST_F(ServerSafety, AMissingOrWrongTokenIsRefused) {
  std::string msg;
  Client none(server_->address(), with(""));
  EXPECT_EQ(code_of([&] { none.load_model(kArm); }, &msg), kUnauthenticated);
  EXPECT_NE(msg.find("authorization"), std::string::npos) << msg;
  Client wrong(server_->address(), with("s3cret-tokeN"));
  EXPECT_EQ(code_of([&] { wrong.load_model(kArm); }), kUnauthenticated);
  EXPECT_EQ(code_of([&] { Client(server_->address(), "nope"); }), kUnauthenticated);  // its Connect
  Client right(server_->address(), "s3cret-token");
  EXPECT_EQ(right.load_model(kArm).nq, 6);
}

TEST_F(ServerSafety, AnOversizedMessageIsRefused) {
  Client client(server_->address(), "s3cret-token");
  const RemoteModel r = client.load_model(kArm);
  EXPECT_EQ(code_of([&] { client.fk(r, Eigen::VectorXd::Zero(300'000)); }), kResourceExhausted);
  EXPECT_EQ(client.fk(r, r.q_initial, {"link6"}).size(), 1u);
  // A picture past the limit comes in chunks: 1024 x 768 RGB is 2.25 MiB.
  const RemoteWorld w = client.create_world(r);
  RenderSettings rs;
  rs.width = 1024;
  rs.height = 768;
  const render::Image image = client.render(w, rs);
  EXPECT_EQ(image.pixels.size(), 1024u * 768 * 3);
  client.close_world(w);
}

TEST_F(ServerSafety, TheWorldLimitIsKept) {
  Client client(server_->address(), "s3cret-token");
  const RemoteModel r = client.load_model(kArm);
  const RemoteWorld a = client.create_world(r), b = client.create_world(r);
  std::string msg;
  EXPECT_EQ(code_of([&] { client.create_world(r); }, &msg), kResourceExhausted);
  EXPECT_NE(msg.find("--max-worlds"), std::string::npos) << msg;
  client.close_world(a);
  const RemoteWorld c = client.create_world(r);
  client.close_world(b);
  client.close_world(c);
}

// SIGTERM during a long Step: the call ends (stopped at a step boundary, CANCELLED, or the
// connection goes), the server exits 0.
TEST(ServerShutdown, SigtermDuringAStepExitsZero) {
  ServerProcess server(data_args());
  Client client(server.address());
  const RemoteModel r = client.load_model(kArm);
  WorldSettings shared;
  shared.shared = true;
  const RemoteWorld w = client.create_world(r, shared);
  std::atomic<int> code{-1};
  std::thread t([&] { code = code_of([&] { client.step(w, 5'000'000, Eigen::VectorXd::Zero(r.nv)); }); });
  Client observer(server.address());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (observer.get_state(w).steps == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(server.stop(), 0);
  t.join();
  EXPECT_NE(code.load(), 0);
}

// One server per port: a second on a port in use refuses to start (gRPC would share it, taking
// half the connections, without GRPC_ARG_ALLOW_REUSEPORT off).
TEST(ServerListen, APortInUseIsRefusedAndUnixSocketsWork) {
  ServerProcess first(data_args());
  const std::string second = std::string("timeout 30 ") + KLIMT_CLI + " serve --listen " + first.address() +
                             " > /dev/null 2>&1";
  const int status = std::system(second.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1) << "124: the second server ran until the timeout";
  Client client(first.address());
  EXPECT_EQ(client.load_model(kUr5).nq, 6);

  const std::string socket = (first.dir() / "klimt.sock").string();
  ServerProcess local(data_args(), "unix:" + socket);
  EXPECT_EQ(local.port(), 0);
  Client over_socket(local.address());
  const RemoteModel r = over_socket.load_model(kUr5);
  EXPECT_EQ(over_socket.fk(r, r.q_initial, {"tool0"}).size(), 1u);
}

}  // namespace
}  // namespace klimt
