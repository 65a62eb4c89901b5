// klimt::Client (include/klimt/client.hpp): each method builds the request, makes the call with
// the token and session metadata, turns the status into ClientError and the reply into klimt
// types. No logic of its own.
#include "klimt/client.hpp"

#include <grpcpp/grpcpp.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include "klimt/v1/klimt.grpc.pb.h"

namespace klimt {

namespace pb = klimt::v1;

namespace {

const char* code_name(int code) {
  static const char* names[] = {"OK", "CANCELLED", "UNKNOWN", "INVALID_ARGUMENT", "DEADLINE_EXCEEDED", "NOT_FOUND",
                                "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
                                "ABORTED", "OUT_OF_RANGE", "UNIMPLEMENTED", "INTERNAL", "UNAVAILABLE", "DATA_LOSS",
                                "UNAUTHENTICATED"};
  return code >= 0 && code <= 16 ? names[code] : "UNKNOWN";
}

void check(const grpc::Status& status) {
  if (!status.ok()) throw ClientError(status.error_code(), status.error_message());
}

template <class Field>
Eigen::VectorXd vec(const Field& f) {
  Eigen::VectorXd v(f.size());
  for (int i = 0; i < f.size(); ++i) v[i] = f[i];
  return v;
}

void put(google::protobuf::RepeatedField<double>* out, const Eigen::VectorXd& v) {
  out->Reserve(static_cast<int>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) out->Add(v[i]);
}

void put_pose(google::protobuf::RepeatedField<double>* out, const Eigen::Isometry3d& X) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out->Add(X.matrix()(r, c));
}

template <class Field>
Eigen::Isometry3d pose(const Field& f) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (f.size() != 16) return X;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) X.matrix()(r, c) = f[r * 4 + c];
  return X;
}

RemoteModel model_from(const pb::ModelDescription& d) {
  RemoteModel m;
  m.id = d.model_id();
  m.name = d.name();
  m.source = d.source();
  m.nq = d.nq();
  m.nv = d.nv();
  m.nq_all = d.nq_all();
  m.joint_names.assign(d.joint_names().begin(), d.joint_names().end());
  m.link_names.assign(d.link_names().begin(), d.link_names().end());
  m.frame_names.assign(d.frame_names().begin(), d.frame_names().end());
  m.lower = vec(d.lower());
  m.upper = vec(d.upper());
  m.q_initial = vec(d.q_initial());
  return m;
}

RemoteWorld world_from(const pb::WorldDescription& d) {
  RemoteWorld w;
  w.id = d.world_id();
  w.model = model_from(d.model());
  w.dt = d.dt();
  w.object_names.assign(d.object_names().begin(), d.object_names().end());
  w.from_scene = d.from_scene();
  w.role = d.role();
  return w;
}

RemoteState state_from(const pb::WorldState& s) {
  RemoteState r;
  r.steps = static_cast<long>(s.steps());
  r.t = s.t();
  r.q = vec(s.q());
  r.v = vec(s.v());
  r.q_all = vec(s.q_all());
  r.tau = vec(s.tau());
  for (const pb::ObjectState& o : s.objects()) {
    r.object_names.push_back(o.name());
    r.object_poses.push_back(pose(o.pose()));
  }
  r.energy = s.energy();
  r.sequence = static_cast<long>(s.sequence());
  return r;
}

IkResult ik_from(const pb::IkReply& r) {
  IkResult o;
  o.q = vec(r.q());
  o.success = r.success();
  o.pos_error = r.pos_error();
  o.rot_error = r.rot_error();
  o.iterations = r.iterations();
  o.restarts = r.restarts();
  o.time_us = r.time_us();
  o.status = r.status() == "solved" ? IkStatus::Solved : r.status() == "out-of-time" ? IkStatus::OutOfTime : IkStatus::IterationLimit;
  o.reason = r.reason();
  return o;
}

void put_ik_options(const IkOptions& o, pb::IkOptions* out) {
  out->set_tolerance_position(o.tolerance_position);
  out->set_tolerance_orientation(o.tolerance_orientation);
  out->set_max_iterations(o.max_iterations);
  out->set_time_budget(o.time_budget);
  out->set_max_restarts(o.max_restarts == 0 ? -1 : o.max_restarts);
  out->set_random_seed(o.seed);
  out->set_null_space(o.null_space == NullSpace::Seed ? "seed" : o.null_space == NullSpace::MidRange ? "mid-range" : "none");
  out->set_null_space_gain(o.null_space_gain);
}

}  // namespace

ClientError::ClientError(int code, const std::string& message)
    : Error(std::string(code_name(code)) + ": " + message), code(code) {}

struct Client::Impl {
  Options options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<pb::Klimt::Stub> stub;
  std::string session;
  // The session's stream, held open by a thread of its own until the client goes.
  std::unique_ptr<grpc::ClientContext> session_ctx;
  std::thread session_thread;

  void prepare(grpc::ClientContext& ctx, bool deadline = true) const {
    if (!options.token.empty()) ctx.AddMetadata("authorization", "Bearer " + options.token);
    if (!session.empty()) ctx.AddMetadata("klimt-session", session);
    if (deadline)
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(static_cast<long>(options.timeout * 1000)));
  }

  template <class Req, class Rep>
  Rep call(grpc::Status (pb::Klimt::Stub::*method)(grpc::ClientContext*, const Req&, Rep*), const Req& req) const {
    grpc::ClientContext ctx;
    prepare(ctx);
    Rep rep;
    check((stub.get()->*method)(&ctx, req, &rep));
    return rep;
  }

  std::vector<std::uint8_t> image_bytes(const pb::RenderRequest& req, int& width, int& height) const {
    grpc::ClientContext ctx;
    prepare(ctx);
    auto reader = stub->Render(&ctx, req);
    pb::ImageChunk chunk;
    std::vector<std::uint8_t> out;
    while (reader->Read(&chunk)) {
      width = chunk.width();
      height = chunk.height();
      if (out.empty()) out.reserve(static_cast<std::size_t>(chunk.total_bytes()));
      out.insert(out.end(), chunk.data().begin(), chunk.data().end());
    }
    check(reader->Finish());
    return out;
  }
};

Client::Client(const std::string& address, const std::string& token) : Client(address, Options{token}) {}

Client::Client(const std::string& address, const Options& options, double connect_timeout)
    : impl_(std::make_unique<Impl>()) {
  Impl& c = *impl_;
  c.options = options;
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_message_mb << 20);
  args.SetMaxSendMessageSize(options.max_message_mb << 20);
  // A receive window large enough for a picture in one go: with HTTP/2's default a 640x480 frame
  // waits for a dozen window updates (twice the time per frame on a loaded machine).
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 8 << 20);
  c.channel = grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
  if (!c.channel->WaitForConnected(std::chrono::system_clock::now() +
                                   std::chrono::milliseconds(static_cast<long>(connect_timeout * 1000))))
    throw ClientError(14, "cannot connect to '" + address + "' within " + std::to_string(connect_timeout) + " s");
  c.stub = pb::Klimt::NewStub(c.channel);
  if (!options.session) return;
  c.session_ctx = std::make_unique<grpc::ClientContext>();
  c.prepare(*c.session_ctx, false);
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  grpc::Status failure;
  // The stream lives on its thread: the first message names the session, then it only waits.
  c.session_thread = std::thread([&c, &m, &cv, &done, &failure] {
    auto reader = c.stub->Connect(c.session_ctx.get(), pb::ConnectRequest());
    pb::ConnectEvent event;
    const bool got = reader->Read(&event);
    {
      std::lock_guard lock(m);
      if (got) c.session = event.session_id();
      else failure = reader->Finish();
      done = true;
    }
    cv.notify_all();
    if (!got) return;
    while (reader->Read(&event)) {
    }
    reader->Finish();
  });
  std::unique_lock lock(m);
  cv.wait(lock, [&] { return done; });
  if (c.session.empty()) {
    lock.unlock();
    c.session_thread.join();
    check(failure.ok() ? grpc::Status(grpc::StatusCode::UNAVAILABLE, "Connect: the server ended the session") : failure);
  }
}

Client::~Client() {
  if (impl_->session_ctx) impl_->session_ctx->TryCancel();
  if (impl_->session_thread.joinable()) impl_->session_thread.join();
}

const std::string& Client::session_id() const { return impl_->session; }

// ---- Models ----

RemoteModel Client::load_model(const std::string& path) {
  pb::LoadModelRequest req;
  req.set_path(path);
  return model_from(impl_->call(&pb::Klimt::Stub::LoadModel, req));
}

RemoteModel Client::load_model_content(const std::string& text, const std::string& format, const std::string& source_name) {
  pb::LoadModelRequest req;
  req.set_content(text);
  req.set_format(format);
  req.set_source_name(source_name);
  return model_from(impl_->call(&pb::Klimt::Stub::LoadModel, req));
}

RemoteModel Client::model_info(const std::string& model_id) {
  pb::ModelRef req;
  req.set_model_id(model_id);
  return model_from(impl_->call(&pb::Klimt::Stub::ModelInfo, req));
}

void Client::close_model(const RemoteModel& model) {
  pb::ModelRef req;
  req.set_model_id(model.id);
  impl_->call(&pb::Klimt::Stub::CloseModel, req);
}

std::vector<Eigen::Isometry3d> Client::fk(const RemoteModel& model, const Eigen::VectorXd& q,
                                          const std::vector<std::string>& frames) {
  pb::FkRequest req;
  req.set_model_id(model.id);
  put(req.mutable_q(), q);
  for (const std::string& f : frames) req.add_frames(f);
  const pb::FkReply rep = impl_->call(&pb::Klimt::Stub::Fk, req);
  std::vector<Eigen::Isometry3d> out;
  for (const pb::FramePose& p : rep.poses()) out.push_back(pose(p.matrix()));
  return out;
}

Eigen::MatrixXd Client::jacobian(const RemoteModel& model, const Eigen::VectorXd& q, const std::string& frame, bool local) {
  pb::JacobianRequest req;
  req.set_model_id(model.id);
  put(req.mutable_q(), q);
  req.set_frame(frame);
  req.set_local(local);
  const pb::Matrix rep = impl_->call(&pb::Klimt::Stub::Jacobian, req);
  Eigen::MatrixXd J(rep.rows(), rep.cols());
  for (int r = 0; r < rep.rows(); ++r)
    for (int c = 0; c < rep.cols(); ++c) J(r, c) = rep.values(r * rep.cols() + c);
  return J;
}

IkResult Client::ik(const RemoteModel& model, const std::string& frame, const Eigen::Isometry3d& target,
                    const Eigen::VectorXd& seed, const IkOptions& options, bool position_only) {
  pb::IkRequest req;
  req.set_model_id(model.id);
  req.set_frame(frame);
  put_pose(req.mutable_target(), target);
  put(req.mutable_seed(), seed);
  req.set_position_only(position_only);
  put_ik_options(options, req.mutable_options());
  return ik_from(impl_->call(&pb::Klimt::Stub::Ik, req));
}

std::vector<IkResult> Client::ik_many(const RemoteModel& model, const std::string& frame,
                                      const std::vector<Eigen::Isometry3d>& targets, bool warm_start,
                                      const IkOptions& options) {
  pb::IkBatchRequest req;
  req.set_model_id(model.id);
  req.set_frame(frame);
  for (const Eigen::Isometry3d& X : targets) put_pose(req.mutable_targets(), X);
  req.set_warm_start(warm_start);
  put_ik_options(options, req.mutable_options());
  const pb::IkBatchReply rep = impl_->call(&pb::Klimt::Stub::IkBatch, req);
  std::vector<IkResult> out;
  for (const pb::IkReply& r : rep.results()) out.push_back(ik_from(r));
  return out;
}

RemotePlan Client::plan(const RemoteModel& model, const std::string& program, const Eigen::VectorXd& q_start,
                        double sample_rate) {
  pb::PlanRequest req;
  req.set_model_id(model.id);
  req.set_program(program);
  put(req.mutable_q_start(), q_start);
  req.set_sample_rate(sample_rate);
  const pb::PlanReply rep = impl_->call(&pb::Klimt::Stub::Plan, req);
  RemotePlan p;
  p.duration = rep.duration();
  p.t.assign(rep.t().begin(), rep.t().end());
  const int n = rep.samples();
  p.q = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(rep.q().data(), n, model.nq);
  p.v = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(rep.v().data(), n, model.nv);
  p.a = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(rep.a().data(), n, model.nv);
  return p;
}

// ---- Worlds ----

namespace {
void put_settings(const WorldSettings& s, pb::CreateWorldRequest& req) {
  req.mutable_options()->set_dt(s.dt);
  req.mutable_options()->set_integrator(s.integrator);
  req.mutable_options()->set_no_ground(!s.ground);
  req.mutable_controller()->set_kind(s.controller);
  req.set_shared(s.shared);
  req.set_lockstep_controllers(s.lockstep_controllers);
}
}  // namespace

RemoteWorld Client::create_world(const RemoteModel& model, const WorldSettings& settings) {
  pb::CreateWorldRequest req;
  req.set_model_id(model.id);
  put_settings(settings, req);
  return world_from(impl_->call(&pb::Klimt::Stub::CreateWorld, req));
}

RemoteWorld Client::create_world_from_scene(const std::string& scene_path, const WorldSettings& settings) {
  pb::CreateWorldRequest req;
  req.set_scene_path(scene_path);
  put_settings(settings, req);
  return world_from(impl_->call(&pb::Klimt::Stub::CreateWorld, req));
}

RemoteWorld Client::join_world(const std::string& world_id, bool as_controller) {
  pb::JoinWorldRequest req;
  req.set_world_id(world_id);
  req.set_as_controller(as_controller);
  return world_from(impl_->call(&pb::Klimt::Stub::JoinWorld, req));
}

RemoteState Client::set_state(const RemoteWorld& world, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  pb::SetStateRequest req;
  req.set_world_id(world.id);
  put(req.mutable_q(), q);
  put(req.mutable_v(), v);
  return state_from(impl_->call(&pb::Klimt::Stub::SetState, req));
}

RemoteState Client::step(const RemoteWorld& world, long n, const Eigen::VectorXd& tau, const std::vector<int>& joints) {
  pb::StepRequest req;
  req.set_world_id(world.id);
  req.set_n(n);
  put(req.mutable_torques()->mutable_values(), tau);
  for (int j : joints) req.add_joints(j);
  return state_from(impl_->call(&pb::Klimt::Stub::Step, req));
}

RemoteState Client::step_to(const RemoteWorld& world, long n, const Eigen::VectorXd& q_ref, const std::vector<int>& joints) {
  pb::StepRequest req;
  req.set_world_id(world.id);
  req.set_n(n);
  put(req.mutable_targets()->mutable_q(), q_ref);
  for (int j : joints) req.add_joints(j);
  return state_from(impl_->call(&pb::Klimt::Stub::Step, req));
}

RemoteState Client::step_program(const RemoteWorld& world, long n) {
  pb::StepRequest req;
  req.set_world_id(world.id);
  req.set_n(n);
  req.set_program(true);
  return state_from(impl_->call(&pb::Klimt::Stub::Step, req));
}

RemoteState Client::get_state(const RemoteWorld& world) {
  pb::WorldRef req;
  req.set_world_id(world.id);
  return state_from(impl_->call(&pb::Klimt::Stub::GetState, req));
}

std::vector<RemoteContact> Client::contacts(const RemoteWorld& world) {
  pb::WorldRef req;
  req.set_world_id(world.id);
  const pb::ContactsReply rep = impl_->call(&pb::Klimt::Stub::Contacts, req);
  std::vector<RemoteContact> out;
  for (const pb::Contact& c : rep.contacts()) {
    RemoteContact r;
    r.body_a = c.body_a();
    r.body_b = c.body_b();
    if (c.point_size() == 3) r.point = Eigen::Vector3d(c.point(0), c.point(1), c.point(2));
    if (c.normal_size() == 3) r.normal = Eigen::Vector3d(c.normal(0), c.normal(1), c.normal(2));
    r.normal_force = c.normal_force();
    out.push_back(r);
  }
  return out;
}

void Client::close_world(const RemoteWorld& world) {
  pb::WorldRef req;
  req.set_world_id(world.id);
  impl_->call(&pb::Klimt::Stub::CloseWorld, req);
}

void Client::watch(const RemoteWorld& world, int every, const std::function<bool(const RemoteState&)>& on_state, bool initial) {
  grpc::ClientContext ctx;
  impl_->prepare(ctx, false);
  pb::WatchRequest req;
  req.set_world_id(world.id);
  req.set_every(every);
  req.set_initial(initial);
  auto reader = impl_->stub->WatchWorld(&ctx, req);
  pb::WorldState s;
  while (reader->Read(&s)) {
    if (!on_state(state_from(s))) {
      ctx.TryCancel();
      while (reader->Read(&s)) {
      }
      reader->Finish();
      return;
    }
  }
  check(reader->Finish());
}

// ---- Pictures and scene runs ----

namespace {
void put_render(const RenderSettings& s, pb::RenderRequest& req) {
  req.set_width(s.width);
  req.set_height(s.height);
  req.set_encoding(s.png ? pb::RenderRequest::PNG : pb::RenderRequest::RGB);
  if (s.camera) {
    pb::Camera* c = req.mutable_camera();
    for (int i = 0; i < 3; ++i) {
      c->add_position(s.camera->position[i]);
      c->add_target(s.camera->target[i]);
      c->add_up(s.camera->up[i]);
    }
    c->set_fov_deg(s.camera->fov_deg);
  }
}

render::Image to_image(std::vector<std::uint8_t> bytes, int width, int height) {
  if (bytes.size() != static_cast<std::size_t>(width) * height * 3)
    throw ClientError(15, "Render: " + std::to_string(bytes.size()) + " bytes for a " + std::to_string(width) + "x" +
                              std::to_string(height) + " RGB image");
  render::Image image;
  image.width = width;
  image.height = height;
  image.channels = 3;
  image.pixels = std::move(bytes);
  return image;
}
}  // namespace

render::Image Client::render(const RemoteModel& model, const Eigen::VectorXd& q, const RenderSettings& settings) {
  pb::RenderRequest req;
  req.set_model_id(model.id);
  put(req.mutable_q(), q);
  RenderSettings s = settings;
  s.png = false;  // pixels, not a file
  put_render(s, req);
  int w = 0, h = 0;
  auto bytes = impl_->image_bytes(req, w, h);
  return to_image(std::move(bytes), w, h);
}

render::Image Client::render(const RemoteWorld& world, const RenderSettings& settings) {
  pb::RenderRequest req;
  req.set_world_id(world.id);
  RenderSettings s = settings;
  s.png = false;
  put_render(s, req);
  int w = 0, h = 0;
  auto bytes = impl_->image_bytes(req, w, h);
  return to_image(std::move(bytes), w, h);
}

std::string Client::render_bytes(const RemoteWorld& world, const RenderSettings& settings) {
  pb::RenderRequest req;
  req.set_world_id(world.id);
  put_render(settings, req);
  int w = 0, h = 0;
  const auto bytes = impl_->image_bytes(req, w, h);
  return std::string(bytes.begin(), bytes.end());
}

RemoteRun Client::run_scene(const std::string& scene_path, const RunSceneSettings& settings,
                            const std::function<void(double, double)>& progress) {
  grpc::ClientContext ctx;
  impl_->prepare(ctx);
  pb::RunSceneRequest req;
  req.set_scene_path(scene_path);
  if (settings.video) req.set_video(*settings.video);
  if (settings.plots) req.set_plots(*settings.plots);
  if (settings.keyframes) req.set_keyframes(*settings.keyframes);
  if (settings.replay) req.set_replay(*settings.replay);
  if (settings.width) req.set_width(*settings.width);
  if (settings.height) req.set_height(*settings.height);
  auto reader = impl_->stub->RunScene(&ctx, req);
  pb::RunSceneEvent e;
  RemoteRun run;
  while (reader->Read(&e)) {
    if (e.has_progress() && progress) progress(e.progress().sim_time(), e.progress().total_time());
    if (e.has_report()) {
      run.run_id = e.report().run_id();
      run.report_json = e.report().report_json();
      run.output_dir = e.report().output_dir();
      run.files.assign(e.report().files().begin(), e.report().files().end());
      run.duration = e.report().duration();
      run.wall_time = e.report().wall_time();
    }
  }
  check(reader->Finish());
  return run;
}

std::string Client::run_file(const std::string& run_id, const std::string& name) {
  grpc::ClientContext ctx;
  impl_->prepare(ctx);
  pb::RunFileRequest req;
  req.set_run_id(run_id);
  req.set_name(name);
  auto reader = impl_->stub->GetRunFile(&ctx, req);
  pb::FileChunk chunk;
  std::string out;
  while (reader->Read(&chunk)) {
    if (out.empty()) out.reserve(static_cast<std::size_t>(chunk.total_bytes()));
    out += chunk.data();
  }
  check(reader->Finish());
  return out;
}

Client::Status Client::server_status() {
  const pb::ServerStatusReply rep = impl_->call(&pb::Klimt::Stub::ServerStatus, pb::ServerStatusRequest());
  return Status{rep.worlds(), rep.models(), rep.sessions()};
}

}  // namespace klimt
