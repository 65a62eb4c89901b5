// klimt render MODEL [--q ...] [--camera SPEC] [--fov DEG] [--size WxH] [--overlay LIST] -o OUT
//
// A still (.png) at the given joint values, or an orbit video (.mp4, .gif, or a PNG sequence
// pattern such as frames/f_%04d.png) of the camera circling the robot.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/render.hpp"

namespace klimt::cli {

namespace {

struct RenderArgs {
  Globals globals;
  std::string model, q, camera, size = "1280x720", overlay, frames, geometry = "auto", out;
  double fov = 0;  // 0: the camera spec's or 40
  int samples = 0;  // 0: MSAA 4 for stills, FXAA for videos
  double orbit = 0;
  double fps = 30;
};

Eigen::Vector3d vec3(const std::string& text, const std::string& what) {
  const std::vector<double> v = parse_numbers(text, what);
  if (v.size() != 3) throw Error(what + ": '" + text + "' is not X,Y,Z");
  return {v[0], v[1], v[2]};
}

void parse_size(const std::string& s, int& w, int& h) {
  const auto x = s.find_first_of("xX");
  char* end = nullptr;
  if (x != std::string::npos) {
    const long a = std::strtol(s.substr(0, x).c_str(), &end, 10);
    const bool ok_a = end && *end == '\0' && x > 0;
    const long b = std::strtol(s.substr(x + 1).c_str(), &end, 10);
    const bool ok_b = end && *end == '\0' && x + 1 < s.size();
    if (ok_a && ok_b && a >= 1 && b >= 1 && a <= 16384 && b <= 16384) {
      w = static_cast<int>(a);
      h = static_cast<int>(b);
      return;
    }
  }
  throw Error("--size: '" + s + "' is not WIDTHxHEIGHT with sides of 1 to 16384 pixels (such as 1280x720)");
}

// The camera: --camera "key=value;..." (see the README), --fov, defaults fitted to the frame.
render::Camera make_camera(const std::string& spec, double fov, const render::Frame& frame, double aspect,
                           const Model& model, const Data& data) {
  std::optional<Eigen::Vector3d> position, target, up;
  std::optional<double> azimuth, elevation, distance, spec_fov;
  std::string follow;
  for (const std::string& item : split(spec, ';')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw Error("--camera: '" + item + "' is not KEY=VALUE");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    const std::string what = "--camera " + key;
    if (key == "position") position = vec3(value, what);
    else if (key == "target") target = vec3(value, what);
    else if (key == "up") up = vec3(value, what);
    else if (key == "azimuth") azimuth = parse_finite(value, what);
    else if (key == "elevation") elevation = parse_finite(value, what);
    else if (key == "distance") distance = parse_finite(value, what);
    else if (key == "fov") spec_fov = parse_finite(value, what);
    else if (key == "follow") follow = value;
    else
      throw Error("--camera: unknown key '" + key +
                  "' (expected position, target, up, azimuth, elevation, distance, follow, fov)");
  }
  if (position && (azimuth || elevation || distance))
    throw Error("--camera: give either position=... or azimuth/elevation/distance, not both");
  if (distance && !(*distance > 0)) throw Error("--camera distance: must be positive");
  if (up && up->norm() < 1e-12) throw Error("--camera up: must not be zero");
  const double fov_deg = fov > 0 ? fov : spec_fov.value_or(40.0);
  if (!(fov_deg > 1 && fov_deg < 170)) throw Error("--fov: " + format_number(fov_deg) + " is not between 1 and 170 degrees");
  if (!follow.empty()) {
    target = frame_pose(data, require_frame(model, follow, "--camera follow")).translation();
  }
  if (position) {
    const Eigen::AlignedBox3d box = frame.bounds();
    const Eigen::Vector3d t = target ? *target : (box.isEmpty() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : Eigen::Vector3d(box.center()));
    if ((*position - t).norm() < 1e-9) throw Error("--camera: position and target are the same point");
    return render::Camera::look_at(*position, t, up.value_or(Eigen::Vector3d::UnitZ()), fov_deg);
  }
  const double az = azimuth.value_or(35), el = elevation.value_or(22);
  if (!target && !distance) return render::auto_frame(frame, aspect, az, el, fov_deg);
  render::Camera c = render::Camera::orbit(target.value_or(Eigen::Vector3d::Zero()), distance.value_or(1.0), az, el, fov_deg);
  if (up) c.up = *up;
  if (!target) {  // a distance without a target: the fitted target, then the distance asked for
    const render::Camera fitted = render::fit(frame, aspect, c);
    return render::Camera::orbit(fitted.target, *distance, az, el, fov_deg);
  }
  if (!distance) {  // a target without a distance: the distance that fits, around that target
    const render::Camera fitted = render::fit(frame, aspect, c);
    return render::Camera::orbit(*target, (fitted.position - fitted.target).norm() + (fitted.target - *target).norm(),
                                 az, el, fov_deg);
  }
  return c;
}

// The TCPs' paths from the initial joint values to q (a straight line in joint space).
void add_trails(render::Frame& frame, const Model& m, const Eigen::VectorXd& q) {
  Data d(m);
  const std::vector<FrameId> tcps = render::tcp_frames(m);
  std::vector<std::vector<Eigen::Vector3d>> paths(tcps.size());
  constexpr int kSteps = 120;
  for (int i = 0; i <= kSteps; ++i) {
    const double s = static_cast<double>(i) / kSteps;
    fk(m, d, m.q_initial + s * (q - m.q_initial));
    for (std::size_t t = 0; t < tcps.size(); ++t) paths[t].push_back(frame_pose(d, tcps[t]).translation());
  }
  for (auto& path : paths) frame.add_trail(std::move(path));
}

int run_render(const RenderArgs& a) {
  int width = 0, height = 0;
  parse_size(a.size, width, height);
  render::FrameOptions options;
  bool trail = false;  // from the same items as the others, so that "frames, trail" draws one too
  for (const std::string& o : split(a.overlay, ',')) {
    if (o.empty()) continue;
    if (o == "frames") options.tcp_axes = true;
    else if (o == "labels") options.joint_labels = true;
    else if (o == "trail") trail = true;
    else throw Error("--overlay: unknown overlay '" + o + "' (expected frames, trail, labels)");
  }
  for (const std::string& f : split(a.frames, ','))
    if (!f.empty()) options.axes_frames.push_back(f);
  if (a.geometry == "auto") options.geometry = render::GeometrySource::Auto;
  else if (a.geometry == "visual") options.geometry = render::GeometrySource::Visual;
  else if (a.geometry == "collision") options.geometry = render::GeometrySource::Collision;
  else if (a.geometry == "generated") options.geometry = render::GeometrySource::Generated;
  else throw Error("--geometry: '" + a.geometry + "' is not auto, visual, collision or generated");
  const bool still = a.out.size() >= 4 && a.out.compare(a.out.size() - 4, 4, ".png") == 0 &&
                     a.out.find('%') == std::string::npos;
  render::VideoFormat format = render::VideoFormat::PngSequence;
  if (!still) {
    try {
      format = render::video_format(a.out);
    } catch (const Error&) {
      throw Error(a.out + ": unknown output format (expected .png, .mp4, .gif, or a PNG sequence pattern such as "
                  "f_%04d.png)");
    }
  }
  if (!still && a.orbit < 0) throw Error("--orbit: " + format_number(a.orbit) + " is not a duration in seconds");
  if (!(a.fps > 0 && a.fps <= 240)) throw Error("--fps: " + format_number(a.fps) + " is not between 0 and 240");

  const Model m = compile(load_chain(a.model, a.globals));
  Data d(m);
  const Eigen::VectorXd q = parse_q(m, a.q);
  fk(m, d, q);
  render::Frame frame = render::build_frame(m, d, options);
  if (trail) add_trails(frame, m, q);
  const double aspect = static_cast<double>(width) / height;
  const render::Camera camera = make_camera(a.camera, a.fov, frame, aspect, m, d);

  render::RenderOptions ro;
  ro.samples = a.samples > 0 ? a.samples : (still ? 4 : 1);
  render::Renderer renderer(width, height, ro);
  if (still) {
    render::write_png(renderer.render(frame, camera), a.out);
    std::printf("wrote %s (%dx%d)\n", a.out.c_str(), width, height);
    return 0;
  }
  // Orbit: the camera circles its target once, at its distance and elevation.
  const double seconds = a.orbit > 0 ? a.orbit : 6.0;
  const int n = std::max(1, static_cast<int>(std::lround(seconds * a.fps)));
  render::VideoOptions vo;
  vo.fps = a.fps;
  render::VideoWriter video(a.out, width, height, vo);
  render::Image image;
  const double az0 = camera.azimuth_deg(), el = camera.elevation_deg(), dist = camera.distance();
  for (int i = 0; i < n; ++i) {
    render::Camera c = render::Camera::orbit(camera.target, dist, az0 + 360.0 * i / n, el, camera.fov_deg);
    c.up = camera.up;
    renderer.render(frame, c, image);
    video.add(image);
  }
  video.finish();
  std::printf("wrote %s (%dx%d, %d frames at %s fps%s)\n", a.out.c_str(), width, height, n,
              format_number(a.fps).c_str(), format == render::VideoFormat::Mp4 && (width % 2 || height % 2)
                                                    ? ", padded to even size for H.264"
                                                    : "");
  return 0;
}

}  // namespace

void add_render(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("render",
                                 "Render the robot offscreen: a PNG, or an orbit video (MP4, GIF, PNG sequence)");
  auto a = std::make_shared<RenderArgs>();
  sub->add_option("MODEL", a->model, "Robot file (.urdf or .yaml)")->required();
  sub->add_option("--q", a->q,
                  "Independent joint values V1,V2,... in `info` order, or NAME=V,... "
                  "(others keep their initial values)");
  sub->add_option("--camera", a->camera,
                  "KEY=VALUE;... with position=X,Y,Z target=X,Y,Z up=X,Y,Z | azimuth=DEG elevation=DEG "
                  "distance=M | follow=FRAME | fov=DEG (default: fitted to the robot)");
  sub->add_option("--fov", a->fov, "Vertical field of view, degrees (default 40)");
  sub->add_option("--size", a->size, "Image size WIDTHxHEIGHT (default 1280x720)");
  sub->add_option("--overlay", a->overlay,
                  "Comma-separated: frames (axes at the TCPs), trail (TCP path from the initial pose to --q), "
                  "labels (joint names)");
  sub->add_option("--frames", a->frames, "Axes at these links or end effectors too (comma-separated)");
  sub->add_option("--geometry", a->geometry, "auto (default), visual, collision or generated");
  sub->add_option("--samples", a->samples, "MSAA samples (default 4 for a PNG, 1 with FXAA for videos)");
  sub->add_option("--orbit", a->orbit, "Video length in seconds for .mp4/.gif/%d.png output (default 6)");
  sub->add_option("--fps", a->fps, "Video frame rate (default 30)");
  sub->add_option("-o,--output", a->out, "Output: .png, .mp4, .gif, or a PNG sequence pattern such as f_%04d.png")
      ->required();
  bind_run(sub, action, a, run_render);
}

}  // namespace klimt::cli
