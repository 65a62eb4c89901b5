// The calls of proto/klimt/v1/klimt.proto over the library: each checks the caller (token,
// session), its arguments (naming the field), looks up ids (naming them), then calls the same
// functions the CLI and the Python module call. No computing of its own.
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
namespace {

namespace fs = std::filesystem;
using grpc::ServerContext;
using grpc::Status;
using grpc::StatusCode;

constexpr const char* kVersion = "klimt 0.1.0";
constexpr std::int64_t kMaxSteps = 10'000'000;
constexpr int kMaxImageSide = 4096;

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

std::string metadata(const ServerContext* ctx, const char* key) {
  const auto& md = ctx->client_metadata();
  const auto it = md.find(key);
  return it == md.end() ? std::string() : std::string(it->second.data(), it->second.size());
}

bool same_secret(const std::string& a, const std::string& b) {
  // Constant time in the contents: a wrong token takes as long however much of it matches.
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i % (b.size() + 1)]);
  return diff == 0;
}

Eigen::VectorXd optional_vector(const google::protobuf::RepeatedField<double>& values, int size, const Eigen::VectorXd& fallback,
                                const std::string& what, const std::string& expected) {
  return values.empty() ? fallback : to_vector(values, size, what, expected);
}

std::string model_has(const Model& m, const char* what, int n) {
  return "the model '" + m.name + "' has " + what + " = " + std::to_string(n);
}

ProfileKind parse_profile(const std::string& text) {
  if (text.empty() || text == "trapezoidal") return ProfileKind::Trapezoidal;
  if (text == "double-s") return ProfileKind::DoubleS;
  if (text == "quintic") return ProfileKind::Quintic;
  invalid("Plan: profile is '" + text + "', expected 'trapezoidal', 'double-s' or 'quintic'");
}

IkOptions ik_options(const pb::IkOptions& o, const char* call) {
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

void put_ik(const IkResult& r, pb::IkReply* out) {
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

class Service final : public pb::Klimt::Service {
 public:
  Service(const Options& options, Registry& registry, Compute& compute, RenderThread& renderer, std::atomic<bool>& stopping)
      : options_(options), reg_(registry), compute_(compute), renderer_(renderer), stopping_(stopping) {
    for (const std::string& d : options.data_dirs) data_dirs_.push_back(fs::weakly_canonical(fs::absolute(d)));
    work_dir_ = options.work_dir;
    load_.package_path = options.package_path;
  }

  // ---- Sessions ----

  Status Connect(ServerContext* ctx, const pb::ConnectRequest* req, grpc::ServerWriter<pb::ConnectEvent>* writer) override {
    return guarded([&] {
      authenticate(ctx);
      std::string id = req->resume();
      if (id.empty()) {
        id = reg_.new_id("s");
        std::lock_guard lock(reg_.mutex);
        reg_.sessions[id] = SessionEntry{id, 1, {}};
      } else {
        std::lock_guard lock(reg_.mutex);
        const auto it = reg_.sessions.find(id);
        if (it == reg_.sessions.end())
          fail(StatusCode::NOT_FOUND, "Connect: no session '" + id + "' (released after its grace period)");
        ++it->second.connections;
      }
      pb::ConnectEvent event;
      event.set_session_id(id);
      event.set_server_version(kVersion);
      writer->Write(event);
      // The stream is the session's lifeline: it ends when the client goes.
      while (!ctx->IsCancelled() && !stopping_) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      std::lock_guard lock(reg_.mutex);
      const auto it = reg_.sessions.find(id);
      if (it != reg_.sessions.end() && --it->second.connections == 0) it->second.disconnected_at = Clock::now();
    });
  }

  Status ServerStatus(ServerContext* ctx, const pb::ServerStatusRequest*, pb::ServerStatusReply* reply) override {
    return guarded([&] {
      authenticate(ctx);
      std::lock_guard lock(reg_.mutex);
      reply->set_worlds(static_cast<int>(reg_.worlds.size()));
      reply->set_models(static_cast<int>(reg_.models.size()));
      reply->set_sessions(static_cast<int>(reg_.sessions.size()));
      reply->set_max_worlds(options_.max_worlds);
      reply->set_max_models(options_.max_models);
      reply->set_max_message_bytes(static_cast<std::int64_t>(options_.max_message_mb) << 20);
      reply->set_compute_threads(options_.compute_threads);
      reply->set_version(kVersion);
    });
  }

  // ---- Models ----

  Status LoadModel(ServerContext* ctx, const pb::LoadModelRequest* req, pb::ModelDescription* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const std::string owner = session(ctx);
      check_model_room("LoadModel");
      Chain chain;
      if (req->has_path()) {
        chain = load_robot(confine(req->path(), "LoadModel: path"), load_);
      } else if (req->has_content()) {
        const std::string& text = req->content();
        std::string format = req->format();
        if (format.empty()) format = text.find_first_not_of(" \t\r\n") != std::string::npos && text[text.find_first_not_of(" \t\r\n")] == '<' ? "urdf" : "yaml";
        if (format != "urdf" && format != "yaml") invalid("LoadModel: format is '" + format + "', expected 'urdf' or 'yaml'");
        std::string name = fs::path(req->source_name()).filename().string();
        if (name.empty()) name = "content." + format;
        // Relative meshes resolve in the first data folder, the only place they may come from.
        const std::string source = data_dirs_.empty() ? name : (data_dirs_[0] / name).string();
        chain = format == "urdf" ? read_urdf(text, source, load_) : read_yaml_robot(text, source, load_);
      } else {
        invalid("LoadModel: give path or content");
      }
      auto entry = std::make_shared<ModelEntry>();
      {
        Compute::Slot slot(compute_);
        entry->model = std::make_shared<const Model>(compile(chain));
      }
      check_meshes(*entry->model, "LoadModel");
      entry->id = reg_.new_id("m");
      entry->owner = owner;
      {
        std::lock_guard lock(reg_.mutex);
        reg_.models[entry->id] = entry;
      }
      reply->set_model_id(entry->id);
      describe(*entry->model, reply);
    });
  }

  Status ModelInfo(ServerContext* ctx, const pb::ModelRef* req, pb::ModelDescription* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const auto m = find_model(req->model_id(), "ModelInfo");
      reply->set_model_id(m->id);
      describe(*m->model, reply);
    });
  }

  Status CloseModel(ServerContext* ctx, const pb::ModelRef* req, pb::Empty*) override {
    return guarded([&] {
      authenticate(ctx);
      const auto m = find_model(req->model_id(), "CloseModel");
      if (m->owner != session(ctx))
        fail(StatusCode::PERMISSION_DENIED, "CloseModel: model '" + m->id + "' belongs to another client");
      std::lock_guard lock(reg_.mutex);
      reg_.models.erase(req->model_id());
    });
  }

  Status Fk(ServerContext* ctx, const pb::FkRequest* req, pb::FkReply* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const auto entry = find_model(req->model_id(), "Fk");
      const Model& m = *entry->model;
      const Eigen::VectorXd q = to_vector(req->q(), m.nq, "Fk: q", model_has(m, "nq", m.nq));
      std::vector<std::pair<std::string, FrameId>> frames;
      for (const std::string& name : req->frames()) frames.emplace_back(name, require_frame(m, name, "Fk: frames"));
      if (frames.empty()) {
        for (size_t b = 0; b < m.bodies.size(); ++b) frames.emplace_back(m.bodies[b].name, FrameId{static_cast<int>(b), -1});
        for (size_t f = 0; f < m.frames.size(); ++f) frames.emplace_back(m.frames[f].name, FrameId{-1, static_cast<int>(f)});
      }
      Compute::Slot slot(compute_);
      Data d(m);
      fk(m, d, q);
      for (const auto& [name, id] : frames) {
        pb::FramePose* p = reply->add_poses();
        p->set_frame(name);
        put_pose(p->mutable_matrix(), frame_pose(d, id));
      }
    });
  }

  Status Jacobian(ServerContext* ctx, const pb::JacobianRequest* req, pb::Matrix* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const auto entry = find_model(req->model_id(), "Jacobian");
      const Model& m = *entry->model;
      const Eigen::VectorXd q = to_vector(req->q(), m.nq, "Jacobian: q", model_has(m, "nq", m.nq));
      if (req->frame().empty()) invalid("Jacobian: frame is empty, expected a link or end effector");
      const FrameId f = require_frame(m, req->frame(), "Jacobian: frame");
      Compute::Slot slot(compute_);
      Data d(m);
      fk(m, d, q);
      Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, m.nv);
      jacobian(m, d, f, req->local() ? Expressed::Local : Expressed::World, J);
      reply->set_rows(6);
      reply->set_cols(m.nv);
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < m.nv; ++c) reply->add_values(J(r, c));
    });
  }

  Status Ik(ServerContext* ctx, const pb::IkRequest* req, pb::IkReply* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const auto entry = find_model(req->model_id(), "Ik");
      const Model& m = *entry->model;
      IkTarget t;
      if (req->frame().empty()) invalid("Ik: frame is empty, expected a link or end effector");
      t.frame = require_frame(m, req->frame(), "Ik: frame");
      t.X_WT = to_pose(req->target(), "Ik: target");
      t.position_only = req->position_only();
      const Eigen::VectorXd seed = optional_vector(req->seed(), m.nq, m.q_initial, "Ik: seed", model_has(m, "nq", m.nq));
      const IkOptions o = ik_options(req->options(), "Ik");
      Compute::Slot slot(compute_);
      IkSolver solver(m);
      put_ik(solver.solve({t}, seed, o), reply);
    });
  }

  Status IkBatch(ServerContext* ctx, const pb::IkBatchRequest* req, pb::IkBatchReply* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const auto entry = find_model(req->model_id(), "IkBatch");
      const Model& m = *entry->model;
      if (req->frame().empty()) invalid("IkBatch: frame is empty, expected a link or end effector");
      const FrameId f = require_frame(m, req->frame(), "IkBatch: frame");
      if (req->targets_size() % 16 != 0)
        invalid("IkBatch: targets has " + std::to_string(req->targets_size()) + " entries, expected 16 per target");
      const int n = req->targets_size() / 16;
      const bool have_seeds = req->seeds_size() > 0;
      if (have_seeds && req->seeds_size() != n * m.nq)
        invalid("IkBatch: seeds has " + std::to_string(req->seeds_size()) + " entries, expected " + std::to_string(n * m.nq) +
                " (one seed of nq = " + std::to_string(m.nq) + " per target)");
      const IkOptions o = ik_options(req->options(), "IkBatch");
      std::vector<IkTarget> targets(1);
      targets[0].frame = f;
      targets[0].position_only = req->position_only();
      std::vector<Eigen::Isometry3d> poses;
      for (int i = 0; i < n; ++i) {
        google::protobuf::RepeatedField<double> one(req->targets().begin() + 16 * i, req->targets().begin() + 16 * (i + 1));
        poses.push_back(to_pose(one, "IkBatch: targets[" + std::to_string(i) + "]"));
      }
      Compute::Slot slot(compute_);
      IkSolver solver(m);
      Eigen::VectorXd seed = m.q_initial;
      for (int i = 0; i < n; ++i) {
        if (ctx->IsCancelled() || stopping_) fail(StatusCode::CANCELLED, "IkBatch: cancelled after " + std::to_string(i) + " targets");
        targets[0].X_WT = poses[i];
        if (have_seeds) seed = Eigen::Map<const Eigen::VectorXd>(req->seeds().data() + i * m.nq, m.nq);
        const IkResult r = solver.solve(targets, seed, o);
        put_ik(r, reply->add_results());
        if (req->warm_start() && !have_seeds) seed = r.q;
      }
    });
  }

  Status Plan(ServerContext* ctx, const pb::PlanRequest* req, pb::PlanReply* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const auto entry = find_model(req->model_id(), "Plan");
      const Model& m = *entry->model;
      if (req->program().empty()) invalid("Plan: program is empty, expected a YAML list of motions");
      const std::vector<Motion> motions = read_program(req->program(), "<program>", m);
      const Eigen::VectorXd q0 = optional_vector(req->q_start(), m.nq, m.q_initial, "Plan: q_start", model_has(m, "nq", m.nq));
      PlanOptions po;
      po.frame = req->frame();
      if (req->rate() < 0 || !std::isfinite(req->rate())) invalid("Plan: rate must be positive");
      if (req->rate() > 0) po.rate = req->rate();
      po.profile = parse_profile(req->profile());
      double rate = req->sample_rate() > 0 ? req->sample_rate() : 100;
      if (!std::isfinite(rate)) invalid("Plan: sample_rate must be finite");
      Compute::Slot slot(compute_);
      const Trajectory trajectory = plan(m, motions, q0, po);
      const double T = trajectory.duration();
      const double max_samples = static_cast<double>(options_.max_message_mb) * (1 << 20) / (8.0 * (m.nq + 2 * m.nv + 1)) / 2;
      if (T * rate + 2 > max_samples)
        fail(StatusCode::RESOURCE_EXHAUSTED, "Plan: " + std::to_string(static_cast<long>(T * rate)) +
                                                 " samples would pass the message limit (--max-message-mb); lower sample_rate");
      Eigen::VectorXd q(m.nq), v(m.nv), a(m.nv);
      auto add = [&](double t) {
        trajectory.sample(t, q, v, a);
        reply->add_t(t);
        for (int i = 0; i < m.nq; ++i) reply->add_q(q[i]);
        for (int i = 0; i < m.nv; ++i) reply->add_v(v[i]);
        for (int i = 0; i < m.nv; ++i) reply->add_a(a[i]);
      };
      long k = 0;
      for (; static_cast<double>(k) / rate < T - 1e-12; ++k) add(static_cast<double>(k) / rate);
      add(T);
      reply->set_samples(static_cast<int>(k + 1));
      reply->set_duration(T);
      for (const Trajectory::Span& s : trajectory.spans()) {
        reply->add_motion_labels(s.label);
        reply->add_motion_start(s.start);
        reply->add_motion_duration(s.duration);
      }
    });
  }

  // ---- Worlds ----

  Status CreateWorld(ServerContext* ctx, const pb::CreateWorldRequest* req, pb::WorldDescription* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const std::string owner = session(ctx);
      check_world_room();
      auto w = std::make_shared<WorldEntry>();
      w->id = reg_.new_id("w");
      w->owner = owner;
      w->shared = req->shared();
      w->lockstep = req->lockstep_controllers() > 1 ? req->lockstep_controllers() : 0;
      if (req->lockstep_controllers() < 0) invalid("CreateWorld: lockstep_controllers must not be negative");
      if (w->lockstep > 64) invalid("CreateWorld: lockstep_controllers is " + std::to_string(w->lockstep) + ", at most 64");
      if (w->lockstep > 0 && !w->shared) invalid("CreateWorld: a lockstep world must be shared (the other controllers join it)");
      w->controllers.insert(owner);
      if (req->has_model_id()) {
        w->model = find_model(req->model_id(), "CreateWorld");
        const Model& m = *w->model->model;
        const pb::WorldOptions& o = req->options();
        sim::WorldOptions wo;
        if (o.dt() < 0 || !std::isfinite(o.dt()) || o.dt() > 1) invalid("CreateWorld: options.dt must lie in (0, 1] s");
        if (o.dt() > 0) wo.dt = o.dt();
        if (!o.integrator().empty()) wo.integrator = sim::parse_integrator(o.integrator());
        wo.gravity = to_vector3(o.gravity(), "CreateWorld: options.gravity", wo.gravity);
        wo.ground = !o.no_ground();
        wo.ground_touches_robot = o.ground_touches_robot();
        wo.self_collision = o.self_collision();
        sim::ControllerOptions co;
        if (!req->controller().kind().empty()) co.kind = sim::parse_controller(req->controller().kind());
        if (req->controller().omega() > 0) co.omega = req->controller().omega();
        if (req->controller().zeta() > 0) co.zeta = req->controller().zeta();
        co.gravity = wo.gravity;
        Compute::Slot slot(compute_);
        w->own_world = std::make_unique<sim::World>(m, wo);
        w->world = w->own_world.get();
        for (int i = 0; i < req->objects_size(); ++i) w->world->add_object(object_spec(req->objects(i), i));
        w->world->set_state(m.q_initial, Eigen::VectorXd::Zero(m.nv));
        w->controller = std::make_unique<sim::Controller>(m, co);
      } else if (req->has_scene_path()) {
        const std::string path = confine(req->scene_path(), "CreateWorld: scene_path");
        auto bundle = std::make_shared<SceneBundle>();
        bundle->scene = read_scene(path);
        check_scene_paths(bundle->scene, "CreateWorld");
        Compute::Slot slot(compute_);
        bundle->assembly = assemble(bundle->scene, load_);
        check_meshes(bundle->assembly.model, "CreateWorld");
        bundle->plan = plan_scene(bundle->scene, bundle->assembly);
        bundle->setup = run::build_simulation(bundle->scene, bundle->assembly, bundle->plan,
                                              object_start_poses(bundle->scene, bundle->assembly));
        w->world = bundle->setup.world.get();
        w->controller = std::make_unique<sim::Controller>(bundle->assembly.model,
                                                          run::controller_options(bundle->scene, bundle->assembly));
        auto model = std::make_shared<ModelEntry>();
        model->id = reg_.new_id("m");
        model->owner = owner;
        // Aliasing: the model lives inside the bundle, which the world keeps.
        model->model = std::shared_ptr<const Model>(bundle, &bundle->assembly.model);
        w->model = model;
        w->scene_model_id = model->id;
        w->scene = std::move(bundle);
      } else {
        invalid("CreateWorld: give model_id or scene_path");
      }
      w->tau = Eigen::VectorXd::Zero(w->model->model->nv);
      fill_state(*w, &w->snapshot);
      {
        std::lock_guard lock(reg_.mutex);
        if (static_cast<int>(reg_.worlds.size()) >= options_.max_worlds) world_limit();
        reg_.worlds[w->id] = w;
        if (w->scene) reg_.models[w->model->id] = w->model;
      }
      describe_world(*w, "controller", reply);
    });
  }

  Status JoinWorld(ServerContext* ctx, const pb::JoinWorldRequest* req, pb::WorldDescription* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const std::string me = session(ctx);
      const auto w = find_world(req->world_id(), "JoinWorld", me);
      std::unique_lock lock(w->mutex);
      check_open(*w, "JoinWorld");
      if (req->as_controller() && !w->controllers.count(me)) {
        if (w->lockstep == 0)
          fail(StatusCode::FAILED_PRECONDITION, "JoinWorld: world '" + w->id +
                                                    "' has one controller, its creator (not a lockstep world); join as an observer");
        if (static_cast<int>(w->controllers.size()) >= w->lockstep)
          fail(StatusCode::RESOURCE_EXHAUSTED,
               "JoinWorld: world '" + w->id + "' has all its " + std::to_string(w->lockstep) + " controllers");
        w->controllers.insert(me);
      }
      describe_world(*w, w->controllers.count(me) ? "controller" : "observer", reply);
    });
  }

  Status SetState(ServerContext* ctx, const pb::SetStateRequest* req, pb::WorldState* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const std::string me = session(ctx);
      const auto w = find_world(req->world_id(), "SetState", me);
      std::unique_lock lock(w->mutex);
      check_open(*w, "SetState");
      check_controller(*w, me, "SetState");
      const Model& m = *w->model->model;
      const Eigen::VectorXd q = to_vector(req->q(), m.nq, "SetState: q", model_has(m, "nq", m.nq));
      const Eigen::VectorXd v = optional_vector(req->v(), m.nv, Eigen::VectorXd::Zero(m.nv), "SetState: v", model_has(m, "nv", m.nv));
      w->world->set_state(q, v);
      fill_state(*w, reply);
      std::lock_guard snapshot(w->snapshot_mutex);
      w->snapshot = *reply;
    });
  }

  Status Step(ServerContext* ctx, const pb::StepRequest* req, pb::WorldState* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const std::string me = session(ctx);
      const auto w = find_world(req->world_id(), "Step", me);
      if (req->n() < 1 || req->n() > kMaxSteps)
        invalid("Step: n is " + std::to_string(req->n()) + ", expected 1 .. " + std::to_string(kMaxSteps));
      std::unique_lock lock(w->mutex);
      check_open(*w, "Step");
      check_controller(*w, me, "Step");
      const StepInput input = step_input(*w, *req);
      if (w->lockstep == 0) {
        run_steps(*w, input, req->n(), ctx);
        fill_state(*w, reply);
        return;
      }
      lockstep(*w, me, input, req->n(), ctx, lock);
      *reply = w->round_result;
    });
  }

  Status GetState(ServerContext* ctx, const pb::WorldRef* req, pb::WorldState* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const auto w = find_world(req->world_id(), "GetState", session(ctx));
      std::unique_lock lock(w->mutex, std::try_to_lock);
      if (!lock.owns_lock()) {
        // A Step is running: the state at its last published step boundary, without waiting.
        {
          std::lock_guard snapshot(w->snapshot_mutex);
          if (w->snapshot.world_id() == w->id) {
            *reply = w->snapshot;
            return;
          }
        }
        lock.lock();  // none published yet: wait for the Step (never with snapshot_mutex held)
      }
      check_open(*w, "GetState");
      fill_state(*w, reply);
    });
  }

  Status Contacts(ServerContext* ctx, const pb::WorldRef* req, pb::ContactsReply* reply) override {
    return guarded([&] {
      authenticate(ctx);
      const auto w = find_world(req->world_id(), "Contacts", session(ctx));
      std::lock_guard lock(w->mutex);
      check_open(*w, "Contacts");
      for (const sim::Contact& c : w->world->contacts()) {
        pb::Contact* o = reply->add_contacts();
        o->set_body_a(c.body_a);
        o->set_body_b(c.body_b);
        put(o->mutable_point(), c.point);
        put(o->mutable_normal(), c.normal);
        o->set_normal_force(c.normal_force);
      }
      reply->set_steps(w->world->steps());
    });
  }

  Status CloseWorld(ServerContext* ctx, const pb::WorldRef* req, pb::Empty*) override {
    return guarded([&] {
      authenticate(ctx);
      const std::string me = session(ctx);
      const auto w = find_world(req->world_id(), "CloseWorld", me);
      if (w->owner != me)
        fail(StatusCode::PERMISSION_DENIED, "CloseWorld: world '" + w->id + "' belongs to another client");
      {
        std::lock_guard lock(reg_.mutex);
        reg_.worlds.erase(w->id);
        if (!w->scene_model_id.empty()) reg_.models.erase(w->scene_model_id);
      }
      Registry::close(*w);
    });
  }

  Status WatchWorld(ServerContext* ctx, const pb::WatchRequest* req, grpc::ServerWriter<pb::WorldState>* writer) override {
    return guarded([&] {
      authenticate(ctx);
      const auto w = find_world(req->world_id(), "WatchWorld", session(ctx));
      if (req->every() < 0) invalid("WatchWorld: every is " + std::to_string(req->every()) + ", expected >= 1");
      auto watcher = std::make_shared<Watcher>();
      watcher->every = std::max(1, req->every());
      {
        std::lock_guard lock(w->mutex);  // no step runs between the first state and the registration
        check_open(*w, "WatchWorld");
        if (req->initial()) {
          pb::WorldState s;
          fill_state(*w, &s);
          s.set_sequence(watcher->sequence++);
          watcher->queue.push_back(std::move(s));
        }
        std::lock_guard wl(w->watch_mutex);
        w->watchers.push_back(watcher);
        ++w->watcher_count;
      }
      bool ended = false;
      while (!ended) {
        std::deque<pb::WorldState> batch;
        {
          std::unique_lock lock(watcher->mutex);
          watcher->cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return watcher->ended || !watcher->queue.empty(); });
          batch.swap(watcher->queue);
          ended = watcher->ended;
        }
        for (const pb::WorldState& s : batch)
          if (!writer->Write(s)) ended = true;
        if (ctx->IsCancelled() || stopping_) break;
      }
      {
        std::lock_guard wl(w->watch_mutex);
        const auto before = w->watchers.size();
        std::erase(w->watchers, watcher);
        if (w->watchers.size() != before) --w->watcher_count;
      }
      if (stopping_ && !watcher->ended) fail(StatusCode::CANCELLED, "WatchWorld: the server is shutting down");
    });
  }

  // ---- Pictures and scene runs ----

  Status Render(ServerContext* ctx, const pb::RenderRequest* req, grpc::ServerWriter<pb::ImageChunk>* writer) override {
    return guarded([&] {
      authenticate(ctx);
      const int width = req->width() == 0 ? 640 : req->width(), height = req->height() == 0 ? 480 : req->height();
      if (width < 1 || width > kMaxImageSide) invalid("Render: width is " + std::to_string(width) + ", expected 1 .. 4096");
      if (height < 1 || height > kMaxImageSide) invalid("Render: height is " + std::to_string(height) + ", expected 1 .. 4096");
      render::Frame frame;
      if (req->has_world_id()) {
        const auto w = find_world(req->world_id(), "Render", session(ctx));
        std::lock_guard lock(w->mutex);
        check_open(*w, "Render");
        frame = world_frame(*w);
      } else if (req->has_model_id()) {
        const auto entry = find_model(req->model_id(), "Render");
        const Model& m = *entry->model;
        const Eigen::VectorXd q = optional_vector(req->q(), m.nq, m.q_initial, "Render: q", model_has(m, "nq", m.nq));
        Data d(m);
        fk(m, d, q);
        frame = render::build_frame(m, d);
      } else {
        invalid("Render: give world_id or model_id");
      }
      render::Camera camera;
      if (req->has_camera()) {
        const pb::Camera& c = req->camera();
        if (c.position().empty() || c.target().empty()) invalid("Render: camera needs position and target");
        camera = render::Camera::look_at(to_vector3(c.position(), "Render: camera.position", {}),
                                         to_vector3(c.target(), "Render: camera.target", {}),
                                         to_vector3(c.up(), "Render: camera.up", Eigen::Vector3d::UnitZ()),
                                         c.fov_deg() > 0 ? c.fov_deg() : 40);
      } else {
        camera = render::auto_frame(frame, static_cast<double>(width) / height);
      }
      const render::Image image = renderer_.render(frame, camera, width, height);
      const std::string bytes = req->encoding() == pb::RenderRequest::PNG
                                    ? render::encode_png(image)
                                    : std::string(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size());
      // Chunks well inside the message limit (the fields around the data need a little room).
      const std::size_t limit = static_cast<std::size_t>(options_.max_message_mb) << 20;
      const std::size_t chunk = std::min<std::size_t>(1 << 20, limit - std::min<std::size_t>(limit / 2, 4096));
      for (std::size_t offset = 0; offset < bytes.size() || offset == 0; offset += chunk) {
        pb::ImageChunk c;
        c.set_width(width);
        c.set_height(height);
        c.set_encoding(req->encoding());
        c.set_total_bytes(static_cast<std::int64_t>(bytes.size()));
        c.set_offset(static_cast<std::int64_t>(offset));
        c.set_data(bytes.substr(offset, chunk));
        if (!writer->Write(c)) fail(StatusCode::CANCELLED, "Render: the client went away");
        if (bytes.empty()) break;
      }
    });
  }

  Status RunScene(ServerContext* ctx, const pb::RunSceneRequest* req, grpc::ServerWriter<pb::RunSceneEvent>* writer) override {
    return guarded([&] {
      authenticate(ctx);
      const std::string path = confine(req->scene_path(), "RunScene: scene_path");
      const Scene scene = read_scene(path);
      check_scene_paths(scene, "RunScene");
      check_meshes(assemble(scene, load_).model, "RunScene");
      RunOptions ro;
      ro.load = load_;
      const std::string run_id = scene.name + "-" + reg_.new_id("r");
      ro.output_dir = (fs::path(work_dir_) / "runs" / run_id).string();
      if (req->has_video()) ro.video = req->video();
      if (req->has_plots()) ro.plots = req->plots();
      if (req->has_keyframes()) ro.keyframes = req->keyframes();
      if (req->has_replay()) ro.replay = req->replay();
      if (req->has_width()) ro.width = req->width();
      if (req->has_height()) ro.height = req->height();
      ro.progress = [&](const RunProgress& p) {
        pb::RunSceneEvent e;
        pb::RunProgress* o = e.mutable_progress();
        o->set_sim_time(p.sim_time);
        o->set_total_time(p.total_time);
        o->set_wall_time(p.wall_time);
        o->set_frames(p.frames);
        writer->Write(e);
      };
      ro.stop = [&]() -> std::string {
        if (stopping_) return "the server is shutting down";
        if (ctx->IsCancelled()) return "cancelled by the client";
        return {};
      };
      RunResult result;
      {
        Compute::Slot slot(compute_);
        try {
          result = run_scene(scene, ro);
        } catch (const Error& e) {
          if (ctx->IsCancelled() || stopping_) fail(StatusCode::CANCELLED, e.what());
          throw;
        }
      }
      pb::RunSceneEvent e;
      pb::RunReport* r = e.mutable_report();
      r->set_report_json(result.report_json);
      r->set_output_dir(result.output_dir);
      for (const std::string& f : result.files) r->add_files(f);
      r->set_duration(result.duration);
      r->set_wall_time(result.wall_time);
      r->set_video_frames(result.video_frames);
      r->set_run_id(run_id);
      writer->Write(e);
    });
  }

  Status GetRunFile(ServerContext* ctx, const pb::RunFileRequest* req, grpc::ServerWriter<pb::FileChunk>* writer) override {
    return guarded([&] {
      authenticate(ctx);
      const std::string& id = req->run_id();
      // A run's folder is one name under runs/; a file one of its files (no way out of it).
      if (id.empty() || id.find('/') != std::string::npos || id == "." || id == "..")
        invalid("GetRunFile: run_id '" + id + "' is not a run's id");
      const fs::path dir = fs::path(work_dir_) / "runs" / id;
      std::error_code ec;
      if (!fs::is_directory(dir, ec)) fail(StatusCode::NOT_FOUND, "GetRunFile: no run '" + id + "'");
      const fs::path name(req->name());
      if (req->name().empty() || name.is_absolute()) invalid("GetRunFile: name '" + req->name() + "' is not a file of the run");
      for (const fs::path& part : name)
        if (part == "..") invalid("GetRunFile: name '" + req->name() + "' leaves the run's folder");
      const fs::path file = dir / name;
      const fs::path real = fs::weakly_canonical(file, ec);
      const fs::path real_dir = fs::weakly_canonical(dir, ec);
      const std::string rd = real_dir.string() + "/";
      if (real.string().compare(0, rd.size(), rd) != 0) invalid("GetRunFile: name '" + req->name() + "' leaves the run's folder");
      if (!fs::is_regular_file(real, ec)) fail(StatusCode::NOT_FOUND, "GetRunFile: run '" + id + "' has no file '" + req->name() + "'");
      std::ifstream in(real, std::ios::binary);
      if (!in) fail(StatusCode::NOT_FOUND, "GetRunFile: cannot read '" + req->name() + "'");
      const std::int64_t total = static_cast<std::int64_t>(fs::file_size(real, ec));
      // Chunks well inside the message limit, as Render's.
      const std::size_t limit = static_cast<std::size_t>(options_.max_message_mb) << 20;
      const std::size_t chunk = std::min<std::size_t>(1 << 20, limit - std::min<std::size_t>(limit / 2, 4096));
      std::string buffer(chunk, '\0');
      std::int64_t offset = 0;
      do {
        in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
        const std::streamsize got = in.gcount();
        pb::FileChunk c;
        c.set_total_bytes(total);
        c.set_offset(offset);
        c.set_data(buffer.data(), static_cast<std::size_t>(got));
        if (!writer->Write(c)) break;  // the client went away
        offset += got;
      } while (in && offset < total);
    });
  }

 private:
  // ---- The caller ----

  void authenticate(const ServerContext* ctx) const {
    if (options_.token.empty()) return;
    std::string given = metadata(ctx, "authorization");
    if (given.empty()) fail(StatusCode::UNAUTHENTICATED, "no authorization metadata (the server wants a token: 'Bearer TOKEN')");
    if (given.rfind("Bearer ", 0) == 0) given = given.substr(7);
    if (!same_secret(given, options_.token)) fail(StatusCode::UNAUTHENTICATED, "wrong token in the authorization metadata");
  }

  /// The caller's session ("" without one); NOT_FOUND for one that was released.
  std::string session(const ServerContext* ctx) {
    const std::string id = metadata(ctx, "klimt-session");
    if (id.empty()) return id;
    std::lock_guard lock(reg_.mutex);
    if (!reg_.sessions.count(id)) fail(StatusCode::NOT_FOUND, "no session '" + id + "' (released after its grace period; Connect again)");
    return id;
  }

  // ---- Paths ----

  /// The canonical path of a file the request names, when it lies inside a --data folder.
  std::string confine(const std::string& path, const std::string& what) const {
    if (path.empty()) invalid(what + " is empty");
    if (data_dirs_.empty())
      fail(StatusCode::PERMISSION_DENIED, what + ": '" + path + "': the server was started without --data, it reads no paths");
    fs::path p(path);
    if (p.is_relative()) {
      // Relative to the first --data folder that has it.
      const fs::path rel = p;
      p = data_dirs_[0] / rel;
      for (const fs::path& d : data_dirs_)
        if (fs::exists(d / rel)) {
          p = d / rel;
          break;
        }
    }
    std::error_code ec;
    const fs::path c = fs::weakly_canonical(p, ec);
    if (!ec)
      for (const fs::path& d : data_dirs_) {
        const auto [end, rest] = std::mismatch(d.begin(), d.end(), c.begin(), c.end());
        if (end == d.end()) return c.string();
      }
    fail(StatusCode::PERMISSION_DENIED, what + ": '" + path + "' lies outside the server's --data folders");
  }

  void check_meshes(const Model& m, const char* call) const {
    for (size_t b = 0; b < m.bodies.size(); ++b)
      for (const auto* list : {&m.visual[b], &m.collision[b]})
        for (const Geometry& g : *list)
          if (g.kind == Geometry::Kind::Mesh && !g.mesh_path.empty())
            confine(g.mesh_path, std::string(call) + ": mesh '" + g.mesh_uri + "' of link '" + m.bodies[b].name + "'");
  }

  void check_scene_paths(const Scene& scene, const char* call) const {
    const fs::path dir = fs::path(scene.source).parent_path();
    for (const SceneRobot& r : scene.robots) {
      fs::path p(r.path);
      if (p.is_relative()) p = dir / p;
      confine(p.string(), std::string(call) + ": robot '" + r.name + "' (" + r.model + ")");
    }
  }

  // ---- Ids ----

  std::shared_ptr<ModelEntry> find_model(const std::string& id, const char* call) {
    if (id.empty()) invalid(std::string(call) + ": model_id is empty");
    std::lock_guard lock(reg_.mutex);
    const auto it = reg_.models.find(id);
    if (it == reg_.models.end()) fail(StatusCode::NOT_FOUND, std::string(call) + ": no model '" + id + "'");
    return it->second;
  }

  /// A world the caller may see: its own, or a shared one.
  std::shared_ptr<WorldEntry> find_world(const std::string& id, const char* call, const std::string& me) {
    if (id.empty()) invalid(std::string(call) + ": world_id is empty");
    std::lock_guard lock(reg_.mutex);
    const auto it = reg_.worlds.find(id);
    if (it == reg_.worlds.end() || (!it->second->shared && it->second->owner != me))
      fail(StatusCode::NOT_FOUND, std::string(call) + ": no world '" + id + "'");
    return it->second;
  }

  static void check_open(const WorldEntry& w, const char* call) {
    if (w.closed) fail(StatusCode::NOT_FOUND, std::string(call) + ": no world '" + w.id + "' (closed)");
  }

  static void check_controller(const WorldEntry& w, const std::string& me, const char* call) {
    if (!w.controllers.count(me))
      fail(StatusCode::PERMISSION_DENIED,
           std::string(call) + ": world '" + w.id + "' is controlled by another client; observers may only read it");
  }

  void check_model_room(const char* call) {
    std::lock_guard lock(reg_.mutex);
    if (static_cast<int>(reg_.models.size()) >= options_.max_models)
      fail(StatusCode::RESOURCE_EXHAUSTED, std::string(call) + ": the server holds " + std::to_string(reg_.models.size()) +
                                               " models, its limit (--max-models); close one with CloseModel");
  }

  void check_world_room() {
    std::lock_guard lock(reg_.mutex);
    if (static_cast<int>(reg_.worlds.size()) >= options_.max_worlds) world_limit();
  }

  [[noreturn]] void world_limit() const {
    fail(StatusCode::RESOURCE_EXHAUSTED, "CreateWorld: the server holds " + std::to_string(options_.max_worlds) +
                                             " worlds, its limit (--max-worlds); close one with CloseWorld");
  }

  // ---- Worlds ----

  static sim::ObjectSpec object_spec(const pb::ObjectSpec& o, int index) {
    const std::string what = "CreateWorld: objects[" + std::to_string(index) + "]";
    sim::ObjectSpec s;
    s.name = o.name().empty() ? "object" + std::to_string(index) : o.name();
    if (o.shape() == "box") {
      s.geometry.kind = Geometry::Kind::Box;
      s.geometry.size = to_vector(o.size(), 3, what + ".size", "a box's x, y, z edges");
    } else if (o.shape() == "sphere") {
      s.geometry.kind = Geometry::Kind::Sphere;
      s.geometry.radius = o.radius();
    } else if (o.shape() == "cylinder") {
      s.geometry.kind = Geometry::Kind::Cylinder;
      s.geometry.radius = o.radius();
      s.geometry.length = o.length();
    } else {
      invalid(what + ".shape is '" + o.shape() + "', expected 'box', 'sphere' or 'cylinder'");
    }
    s.mass = o.mass();
    if (!o.pose().empty()) s.pose = to_pose(o.pose(), what + ".pose");
    return s;
  }

  void describe_world(const WorldEntry& w, const char* role, pb::WorldDescription* out) const {
    out->set_world_id(w.id);
    out->set_model_id(w.model->id);
    out->mutable_model()->set_model_id(w.model->id);
    describe(*w.model->model, out->mutable_model());
    out->set_dt(w.world->options().dt);
    for (int i = 0; i < w.world->object_count(); ++i) out->add_object_names(w.world->object(i).name);
    out->set_from_scene(w.scene != nullptr);
    out->set_program_duration(w.scene ? w.scene->plan.duration : 0);
    out->set_role(role);
    out->set_lockstep_controllers(w.lockstep);
  }

  static void fill_state(const WorldEntry& w, pb::WorldState* out) {
    const sim::World& world = *w.world;
    out->set_world_id(w.id);
    out->set_steps(world.steps());
    out->set_t(world.time());
    put(out->mutable_q(), world.q());
    put(out->mutable_v(), world.v());
    put(out->mutable_q_all(), world.q_all());
    put(out->mutable_tau(), w.tau);
    out->clear_objects();
    for (int i = 0; i < world.object_count(); ++i) {
      pb::ObjectState* o = out->add_objects();
      o->set_name(world.object(i).name);
      put_pose(o->mutable_pose(), world.object_pose(i));
      put(o->mutable_velocity(), world.object_velocity(i));
    }
    out->set_energy(world.energy());
  }

  StepInput step_input(const WorldEntry& w, const pb::StepRequest& req) const {
    const Model& m = *w.model->model;
    StepInput in;
    switch (req.input_case()) {
      case pb::StepRequest::kTorques:
        in.kind = StepInput::Kind::Torque;
        in.values = to_vector(req.torques().values(), m.nv, "Step: torques", model_has(m, "nv", m.nv));
        break;
      case pb::StepRequest::kTargets:
        in.kind = StepInput::Kind::Target;
        in.values = to_vector(req.targets().q(), m.nq, "Step: targets.q", model_has(m, "nq", m.nq));
        in.velocities = optional_vector(req.targets().v(), m.nv, Eigen::VectorXd::Zero(m.nv), "Step: targets.v",
                                        model_has(m, "nv", m.nv));
        break;
      case pb::StepRequest::kProgram:
        if (!w.scene) fail(StatusCode::FAILED_PRECONDITION, "Step: program: world '" + w.id + "' was made from a model, not a scene");
        in.kind = StepInput::Kind::Program;
        break;
      default:
        // No input: the torques of the last step go on.
        in.kind = StepInput::Kind::Torque;
        in.values = w.tau;
    }
    for (int j : req.joints()) {
      const int size = in.kind == StepInput::Kind::Target ? m.nq : m.nv;
      if (j < 0 || j >= size) invalid("Step: joints has " + std::to_string(j) + ", expected 0 .. " + std::to_string(size - 1));
      in.joints.push_back(j);
    }
    return in;
  }

  /// Steps the world n times (world mutex held); stops at a step boundary when the call is
  /// cancelled or the server shuts down.
  void run_steps(WorldEntry& w, const StepInput& in, std::int64_t n, ServerContext* ctx) {
    Compute::Slot slot(compute_);
    sim::World& world = *w.world;
    const Model& m = *w.model->model;
    auto stop_check = [&](std::int64_t k) {
      if (world.steps() % WorldEntry::kSnapshotSteps == 0 || k + 1 == n) publish(w);
      if ((k & 255) == 255 && (ctx->IsCancelled() || stopping_))
        fail(StatusCode::CANCELLED, "Step: stopped after " + std::to_string(k + 1) + " of " + std::to_string(n) +
                                        " steps (world '" + w.id + "' stands at step " + std::to_string(world.steps()) + ")");
    };
    switch (in.kind) {
      case StepInput::Kind::Torque:
        w.tau = in.values;
        world.set_torque(w.tau);
        for (std::int64_t k = 0; k < n; ++k) {
          world.step();
          notify(w);
          stop_check(k);
        }
        break;
      case StepInput::Kind::Target: {
        Eigen::VectorXd q(m.nq), v(m.nv), a = Eigen::VectorXd::Zero(m.nv), tau(m.nv);
        Eigen::VectorXi saturated(m.nv);
        for (std::int64_t k = 0; k < n; ++k) {
          q = world.q();
          v = world.v();
          // The controller measures the motor of an elastic joint (sim.hpp).
          for (size_t i = 0; i < m.motors.size(); ++i) {
            const JointInfo& j = m.joints[m.motors[i]];
            q[j.iq] = world.motor_q()[static_cast<Eigen::Index>(i)];
            v[j.iv] = world.motor_v()[static_cast<Eigen::Index>(i)];
          }
          w.controller->compute(q, v, in.values, in.velocities, a, tau, saturated);
          world.set_torque(tau);
          world.step();
          w.tau = tau;
          notify(w);
          stop_check(k);
        }
        break;
      }
      case StepInput::Kind::Program:
        for (std::int64_t k = 0; k < n; ++k) {
          w.scene->setup.simulation->step();
          notify(w);
          stop_check(k);
        }
        break;
    }
  }

  static void publish(WorldEntry& w) {
    pb::WorldState s;
    fill_state(w, &s);
    std::lock_guard lock(w.snapshot_mutex);
    w.snapshot = std::move(s);
  }

  /// Hands the state to the watchers whose k-th step this is.
  static void notify(WorldEntry& w) {
    if (w.watcher_count.load(std::memory_order_relaxed) == 0) return;
    std::lock_guard lock(w.watch_mutex);
    const long steps = w.world->steps();
    for (const auto& watcher : w.watchers) {
      if (steps % watcher->every != 0) continue;
      pb::WorldState s;
      fill_state(w, &s);
      std::lock_guard wl(watcher->mutex);
      s.set_sequence(watcher->sequence++);
      if (watcher->queue.size() >= Watcher::kCapacity) watcher->queue.pop_front();
      watcher->queue.push_back(std::move(s));
      watcher->cv.notify_one();
    }
  }

  /// A lockstep round: the input waits until every controller has sent one, then the last to
  /// arrive steps the world for all of them.
  void lockstep(WorldEntry& w, const std::string& me, const StepInput& input, std::int64_t n, ServerContext* ctx,
                std::unique_lock<std::mutex>& lock) {
    if (w.round_inputs.count(me))
      fail(StatusCode::FAILED_PRECONDITION, "Step: this client already sent its input for the round of world '" + w.id + "'");
    if (!w.round_inputs.empty()) {
      const StepInput& first = w.round_inputs.begin()->second;
      if (n != w.round_n)
        invalid("Step: n is " + std::to_string(n) + ", the round of world '" + w.id + "' steps " + std::to_string(w.round_n));
      if (first.kind != input.kind)
        invalid("Step: the other controllers of world '" + w.id + "' sent another kind of input (torques, targets, program)");
    }
    w.round_inputs[me] = input;
    w.round_n = n;
    const std::uint64_t generation = w.round_generation;
    for (;;) {
      if (w.round_generation != generation) break;
      if (static_cast<int>(w.round_inputs.size()) >= w.lockstep) {
        complete_round(w, ctx);
        break;
      }
      w.round_cv.wait_for(lock, std::chrono::milliseconds(50));
      if (w.round_generation != generation) break;
      if (w.closed) fail(StatusCode::NOT_FOUND, "Step: no world '" + w.id + "' (closed while waiting for the round)");
      if (ctx->IsCancelled() || stopping_) {
        w.round_inputs.erase(me);
        fail(StatusCode::CANCELLED, "Step: cancelled while waiting for the other controllers of world '" + w.id + "'");
      }
    }
    if (w.round_error) throw *w.round_error;
  }

  void complete_round(WorldEntry& w, ServerContext* ctx) {
    const Model& m = *w.model->model;
    StepInput merged;
    merged.kind = w.round_inputs.begin()->second.kind;
    if (merged.kind == StepInput::Kind::Torque) merged.values = Eigen::VectorXd::Zero(m.nv);
    if (merged.kind == StepInput::Kind::Target) {
      merged.values = w.world->q();
      merged.velocities = Eigen::VectorXd::Zero(m.nv);
    }
    for (const auto& [session, in] : w.round_inputs) {
      if (in.kind == StepInput::Kind::Program) continue;
      if (in.joints.empty()) {
        merged.values = in.values;
        if (in.kind == StepInput::Kind::Target) merged.velocities = in.velocities;
      }
      for (int j : in.joints) {
        merged.values[j] = in.values[j];
        if (in.kind == StepInput::Kind::Target && j < m.nv) merged.velocities[j] = in.velocities[j];
      }
    }
    w.round_inputs.clear();
    w.round_error.reset();
    try {
      run_steps(w, merged, w.round_n, ctx);
    } catch (const RpcError& e) {
      w.round_error = e;
    } catch (const sim::DivergenceError& e) {
      w.round_error = RpcError{StatusCode::ABORTED, e.what()};
    } catch (const Error& e) {
      w.round_error = RpcError{StatusCode::INVALID_ARGUMENT, e.what()};
    }
    fill_state(w, &w.round_result);
    ++w.round_generation;
    w.round_cv.notify_all();
  }

  /// The frame of a world as it stands: the robot at Bullet's coordinates, the objects.
  static render::Frame world_frame(const WorldEntry& w) {
    const Model& m = *w.model->model;
    Data d(m);
    d.q_all = w.world->q_all();
    fk_from_all(m, d);
    render::Frame frame = render::build_frame(m, d);
    for (int i = 0; i < w.world->object_count(); ++i) {
      Geometry g = w.world->object(i).geometry;
      g.origin = Origin{};  // the object's pose places it
      Eigen::Vector4d rgba(0.8, 0.3, 0.2, 1.0);
      if (w.scene && i < static_cast<int>(w.scene->scene.objects.size())) rgba = w.scene->scene.objects[i].color;
      frame.add_geometry(g, w.world->object_pose(i), rgba);
    }
    const sim::WorldOptions& o = w.world->options();
    frame.ground.visible = o.ground;
    frame.ground.z = o.ground_height;
    return frame;
  }

  const Options options_;
  Registry& reg_;
  Compute& compute_;
  RenderThread& renderer_;
  std::atomic<bool>& stopping_;
  std::vector<fs::path> data_dirs_;
  std::string work_dir_;
  LoadOptions load_;
};

}  // namespace

std::unique_ptr<grpc::Service> make_service(const Options& options, Registry& registry, Compute& compute,
                                            RenderThread& renderer, std::atomic<bool>& stopping) {
  return std::make_unique<Service>(options, registry, compute, renderer, stopping);
}

}  // namespace klimt::server
