// The service's sessions and model calls, and the checks of the caller shared by every call
// (service.hpp).
#include "server/service.hpp"

namespace klimt::server {

Status Service::Connect(ServerContext* ctx, const pb::ConnectRequest* req, grpc::ServerWriter<pb::ConnectEvent>* writer) {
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

Status Service::ServerStatus(ServerContext* ctx, const pb::ServerStatusRequest*, pb::ServerStatusReply* reply) {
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

Status Service::LoadModel(ServerContext* ctx, const pb::LoadModelRequest* req, pb::ModelDescription* reply) {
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

Status Service::ModelInfo(ServerContext* ctx, const pb::ModelRef* req, pb::ModelDescription* reply) {
  return guarded([&] {
    authenticate(ctx);
    const auto m = find_model(req->model_id(), "ModelInfo");
    reply->set_model_id(m->id);
    describe(*m->model, reply);
  });
}

Status Service::CloseModel(ServerContext* ctx, const pb::ModelRef* req, pb::Empty*) {
  return guarded([&] {
    authenticate(ctx);
    const auto m = find_model(req->model_id(), "CloseModel");
    if (m->owner != session(ctx))
      fail(StatusCode::PERMISSION_DENIED, "CloseModel: model '" + m->id + "' belongs to another client");
    std::lock_guard lock(reg_.mutex);
    reg_.models.erase(req->model_id());
  });
}

Status Service::Fk(ServerContext* ctx, const pb::FkRequest* req, pb::FkReply* reply) {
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

Status Service::Jacobian(ServerContext* ctx, const pb::JacobianRequest* req, pb::Matrix* reply) {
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

Status Service::Ik(ServerContext* ctx, const pb::IkRequest* req, pb::IkReply* reply) {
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

Status Service::IkBatch(ServerContext* ctx, const pb::IkBatchRequest* req, pb::IkBatchReply* reply) {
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

Status Service::Plan(ServerContext* ctx, const pb::PlanRequest* req, pb::PlanReply* reply) {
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

void Service::authenticate(const ServerContext* ctx) const {
  if (options_.token.empty()) return;
  std::string given = metadata(ctx, "authorization");
  if (given.empty()) fail(StatusCode::UNAUTHENTICATED, "no authorization metadata (the server wants a token: 'Bearer TOKEN')");
  if (given.rfind("Bearer ", 0) == 0) given = given.substr(7);
  if (!same_secret(given, options_.token)) fail(StatusCode::UNAUTHENTICATED, "wrong token in the authorization metadata");
}

std::string Service::session(const ServerContext* ctx) {
  const std::string id = metadata(ctx, "klimt-session");
  if (id.empty()) return id;
  std::lock_guard lock(reg_.mutex);
  if (!reg_.sessions.count(id)) fail(StatusCode::NOT_FOUND, "no session '" + id + "' (released after its grace period; Connect again)");
  return id;
}

std::string Service::confine(const std::string& path, const std::string& what) const {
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

void Service::check_meshes(const Model& m, const char* call) const {
  for (size_t b = 0; b < m.bodies.size(); ++b)
    for (const auto* list : {&m.visual[b], &m.collision[b]})
      for (const Geometry& g : *list)
        if (g.kind == Geometry::Kind::Mesh && !g.mesh_path.empty())
          confine(g.mesh_path, std::string(call) + ": mesh '" + g.mesh_uri + "' of link '" + m.bodies[b].name + "'");
}

void Service::check_scene_paths(const Scene& scene, const char* call) const {
  const fs::path dir = fs::path(scene.source).parent_path();
  for (const SceneRobot& r : scene.robots) {
    fs::path p(r.path);
    if (p.is_relative()) p = dir / p;
    confine(p.string(), std::string(call) + ": robot '" + r.name + "' (" + r.model + ")");
  }
}

std::shared_ptr<ModelEntry> Service::find_model(const std::string& id, const char* call) {
  if (id.empty()) invalid(std::string(call) + ": model_id is empty");
  std::lock_guard lock(reg_.mutex);
  const auto it = reg_.models.find(id);
  if (it == reg_.models.end()) fail(StatusCode::NOT_FOUND, std::string(call) + ": no model '" + id + "'");
  return it->second;
}

void Service::check_model_room(const char* call) {
  std::lock_guard lock(reg_.mutex);
  if (static_cast<int>(reg_.models.size()) >= options_.max_models)
    fail(StatusCode::RESOURCE_EXHAUSTED, std::string(call) + ": the server holds " + std::to_string(reg_.models.size()) +
                                             " models, its limit (--max-models); close one with CloseModel");
}

std::unique_ptr<grpc::Service> make_service(const Options& options, Registry& registry, Compute& compute,
                                            RenderThread& renderer, std::atomic<bool>& stopping) {
  return std::make_unique<Service>(options, registry, compute, renderer, stopping);
}

}  // namespace klimt::server
