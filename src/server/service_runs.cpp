// The service's pictures and scene runs: Render, RunScene and GetRunFile (service.hpp).
#include "server/service.hpp"

namespace klimt::server {

Status Service::Render(ServerContext* ctx, const pb::RenderRequest* req, grpc::ServerWriter<pb::ImageChunk>* writer) {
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

Status Service::RunScene(ServerContext* ctx, const pb::RunSceneRequest* req, grpc::ServerWriter<pb::RunSceneEvent>* writer) {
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

Status Service::GetRunFile(ServerContext* ctx, const pb::RunFileRequest* req, grpc::ServerWriter<pb::FileChunk>* writer) {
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

render::Frame Service::world_frame(const WorldEntry& w) {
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

}  // namespace klimt::server
