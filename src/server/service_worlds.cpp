// The service's world calls: create, join, set, step (lockstep rounds), state, contacts, watch,
// close (service.hpp).
#include "server/service.hpp"

namespace klimt::server {

Status Service::CreateWorld(ServerContext* ctx, const pb::CreateWorldRequest* req, pb::WorldDescription* reply) {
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
      if (o.has_self_collision()) wo.self_collision = o.self_collision();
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

Status Service::JoinWorld(ServerContext* ctx, const pb::JoinWorldRequest* req, pb::WorldDescription* reply) {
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

Status Service::SetState(ServerContext* ctx, const pb::SetStateRequest* req, pb::WorldState* reply) {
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

Status Service::Step(ServerContext* ctx, const pb::StepRequest* req, pb::WorldState* reply) {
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

Status Service::GetState(ServerContext* ctx, const pb::WorldRef* req, pb::WorldState* reply) {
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

Status Service::Contacts(ServerContext* ctx, const pb::WorldRef* req, pb::ContactsReply* reply) {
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

Status Service::CloseWorld(ServerContext* ctx, const pb::WorldRef* req, pb::Empty*) {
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

Status Service::WatchWorld(ServerContext* ctx, const pb::WatchRequest* req, grpc::ServerWriter<pb::WorldState>* writer) {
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

std::shared_ptr<WorldEntry> Service::find_world(const std::string& id, const char* call, const std::string& me) {
  if (id.empty()) invalid(std::string(call) + ": world_id is empty");
  std::lock_guard lock(reg_.mutex);
  const auto it = reg_.worlds.find(id);
  if (it == reg_.worlds.end() || (!it->second->shared && it->second->owner != me))
    fail(StatusCode::NOT_FOUND, std::string(call) + ": no world '" + id + "'");
  return it->second;
}

void Service::check_open(const WorldEntry& w, const char* call) {
  if (w.closed) fail(StatusCode::NOT_FOUND, std::string(call) + ": no world '" + w.id + "' (closed)");
}

void Service::check_controller(const WorldEntry& w, const std::string& me, const char* call) {
  if (!w.controllers.count(me))
    fail(StatusCode::PERMISSION_DENIED,
         std::string(call) + ": world '" + w.id + "' is controlled by another client; observers may only read it");
}

void Service::check_world_room() {
  std::lock_guard lock(reg_.mutex);
  if (static_cast<int>(reg_.worlds.size()) >= options_.max_worlds) world_limit();
}

sim::ObjectSpec Service::object_spec(const pb::ObjectSpec& o, int index) {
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

void Service::describe_world(const WorldEntry& w, const char* role, pb::WorldDescription* out) const {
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

void Service::fill_state(const WorldEntry& w, pb::WorldState* out) {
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

StepInput Service::step_input(const WorldEntry& w, const pb::StepRequest& req) const {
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

void Service::run_steps(WorldEntry& w, const StepInput& in, std::int64_t n, ServerContext* ctx) {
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

void Service::publish(WorldEntry& w) {
  pb::WorldState s;
  fill_state(w, &s);
  std::lock_guard lock(w.snapshot_mutex);
  w.snapshot = std::move(s);
}

void Service::notify(WorldEntry& w) {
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

void Service::lockstep(WorldEntry& w, const std::string& me, const StepInput& input, std::int64_t n, ServerContext* ctx,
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

void Service::complete_round(WorldEntry& w, ServerContext* ctx) {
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

}  // namespace klimt::server
