// Offscreen rendering (OSMesa) and scene runs.
#include <optional>

#include "common.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/render.hpp"
#include "klimt/scene.hpp"

namespace klimt::python {
namespace {

/// A Renderer with the frame description of the model it drew last (rebuilt for another model,
/// only moved for new joint values).
struct PyRenderer {
  PyRenderer(int w, int h, const render::RenderOptions& o) : renderer(w, h, o) {}
  render::Renderer renderer;
  ModelPtr model;
  std::string frame_key;
  std::optional<Data> data;
  render::Frame frame;
  std::mutex mutex;
};

render::GeometrySource parse_geometry(const std::string& s) {
  if (s == "auto") return render::GeometrySource::Auto;
  if (s == "visual") return render::GeometrySource::Visual;
  if (s == "collision") return render::GeometrySource::Collision;
  if (s == "generated") return render::GeometrySource::Generated;
  throw py::value_error("render: geometry is '" + s + "', expected 'auto', 'visual', 'collision' or 'generated'");
}

std::optional<Eigen::Vector3d> vec3_item(const py::dict& d, const char* key) {
  if (!d.contains(key)) return std::nullopt;
  const std::string what = "camera['" + std::string(key) + "']";
  return Eigen::Vector3d(as_vector(vector_arg(d[key], 3, "render", what.c_str())));
}

/// The camera argument, read while the GIL is held: None (fitted to the robot from azimuth 35,
/// elevation 22, as `klimt render`), or a dict with position/target/up/fov (a look-at camera) or
/// azimuth/elevation/fov (fitted from that direction).
struct CameraSpec {
  std::optional<Eigen::Vector3d> position, target, up;
  double fov = 40, azimuth = 35, elevation = 22;
};

CameraSpec camera_spec(const py::object& camera) {
  CameraSpec c;
  if (camera.is_none()) return c;
  if (!py::isinstance<py::dict>(camera))
    throw py::value_error("render: camera must be None or a dict of position, target, up, fov or azimuth, elevation, fov");
  const py::dict d = camera.cast<py::dict>();
  for (const auto& item : d) {
    const std::string k = py::str(item.first);
    if (k != "position" && k != "target" && k != "up" && k != "fov" && k != "azimuth" && k != "elevation")
      throw py::value_error("render: camera has the unknown key '" + k +
                            "' (expected position, target, up, fov, azimuth, elevation)");
  }
  if (d.contains("fov")) c.fov = d["fov"].cast<double>();
  if (d.contains("azimuth")) c.azimuth = d["azimuth"].cast<double>();
  if (d.contains("elevation")) c.elevation = d["elevation"].cast<double>();
  c.position = vec3_item(d, "position");
  c.target = vec3_item(d, "target");
  c.up = vec3_item(d, "up");
  if (c.position && (d.contains("azimuth") || d.contains("elevation")))
    throw py::value_error("render: camera gives position and azimuth/elevation; give one or the other");
  return c;
}

render::Camera make_camera(const CameraSpec& c, const render::Frame& frame, double aspect) {
  if (c.position) {
    const Eigen::AlignedBox3d box = frame.bounds();
    const Eigen::Vector3d target =
        c.target.value_or(box.isEmpty() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : Eigen::Vector3d(box.center()));
    if ((*c.position - target).norm() < 1e-9) throw Error("render: camera position and target are the same point");
    return render::Camera::look_at(*c.position, target, c.up.value_or(Eigen::Vector3d::UnitZ()), c.fov);
  }
  return render::auto_frame(frame, aspect, c.azimuth, c.elevation, c.fov);
}

render::RenderOptions render_options(int samples, bool fxaa, bool shadows, bool sky) {
  render::RenderOptions o;
  o.samples = samples;
  o.fxaa = fxaa;
  o.shadow_map = shadows ? 0 : -1;
  o.sky = sky;
  return o;
}

py::array image_array(render::Image&& image) {
  const std::vector<py::ssize_t> shape{image.height, image.width, image.channels};
  return owning_bytes(std::move(image.pixels), shape);
}

py::array draw(PyRenderer& r, const ModelPtr& mo, const py::object& q, const py::object& camera,
               const std::string& geometry, bool tcp_axes) {
  const Array qa = q.is_none() ? Array() : vector_arg(q, mo->nq, "render", "q", model_has(*mo, "nq", mo->nq));
  const Eigen::VectorXd qv = q.is_none() ? mo->q_initial : Eigen::VectorXd(as_vector(qa));
  render::FrameOptions fo;
  fo.geometry = parse_geometry(geometry);
  fo.tcp_axes = tcp_axes;
  const std::string key = geometry + (tcp_axes ? "+axes" : "");
  const CameraSpec spec = camera_spec(camera);
  render::Image image;
  {
    // The renderer's mutex is taken without the GIL (its holder never waits for the GIL).
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(r.mutex);
    if (r.model != mo || r.frame_key != key) {
      r.data.emplace(*mo);
      fk(*mo, *r.data, qv);
      r.frame = render::build_frame(*mo, *r.data, fo);
      r.model = mo;
      r.frame_key = key;
    } else {
      fk(*mo, *r.data, qv);
      render::update_poses(r.frame, *mo, *r.data);
    }
    const double aspect = static_cast<double>(r.renderer.width()) / r.renderer.height();
    r.renderer.render(r.frame, make_camera(spec, r.frame, aspect), image);
  }
  return image_array(std::move(image));
}

}  // namespace

void bind_render(py::module_& m) {
  py::class_<PyRenderer>(m, "Renderer",
                         "Renderer(width=640, height=480, *, samples=4, fxaa=True, shadows=True, sky=True)\n\n"
                         "An offscreen OpenGL renderer (OSMesa) for many pictures: meshes are uploaded once and the "
                         "frame of the last model is moved, not rebuilt. Use it on one thread.")
      .def(py::init([](int w, int h, int samples, bool fxaa, bool shadows, bool sky) {
             py::gil_scoped_release release;
             return new PyRenderer(w, h, render_options(samples, fxaa, shadows, sky));
           }),
           py::arg("width") = 640, py::arg("height") = 480, py::kw_only(), py::arg("samples") = 4,
           py::arg("fxaa") = true, py::arg("shadows") = true, py::arg("sky") = true)
      .def_property_readonly("width", [](const PyRenderer& r) { return r.renderer.width(); })
      .def_property_readonly("height", [](const PyRenderer& r) { return r.renderer.height(); })
      .def_property_readonly("gl_info", [](const PyRenderer& r) { return r.renderer.gl_info(); })
      .def("render", &draw, py::arg("model"), py::arg("q") = py::none(), py::arg("camera") = py::none(),
           py::arg("geometry") = "auto", py::arg("tcp_axes") = false,
           "The robot at q (default q_initial) as a new (height, width, 3) uint8 array (rows top-down). camera: None "
           "(fitted), or a dict of position, target, up, fov (degrees) or azimuth, elevation, fov. Without the GIL.");
  m.def("render",
        [](const ModelPtr& mo, const py::object& q, int width, int height, const py::object& camera, int samples,
           const std::string& geometry, bool tcp_axes) {
          std::unique_ptr<PyRenderer> r;
          {
            py::gil_scoped_release release;
            r = std::make_unique<PyRenderer>(width, height, render_options(samples, true, true, true));
          }
          return draw(*r, mo, q, camera, geometry, tcp_axes);
        },
        py::arg("model"), py::arg("q") = py::none(), py::arg("width") = 640, py::arg("height") = 480,
        py::arg("camera") = py::none(), py::kw_only(), py::arg("samples") = 4, py::arg("geometry") = "auto",
        py::arg("tcp_axes") = false,
        "One picture of the robot at q: a new (height, width, 3) uint8 array, as `klimt render MODEL --q ... -o "
        "X.png` draws it (MSAA 4). For many pictures keep a klimt.Renderer. Without the GIL.");

  m.def("_run_scene",
        [](const std::string& path, const std::string& out_dir, std::optional<bool> video, std::optional<bool> plots,
           std::optional<bool> gif, std::optional<bool> frames, std::optional<int> width, std::optional<int> height,
           std::optional<double> fps, const std::optional<std::vector<std::string>>& package_paths) {
          RunOptions o;
          o.output_dir = out_dir;
          o.video = video;
          o.plots = plots;
          o.gif = gif;
          o.frames = frames;
          o.width = width;
          o.height = height;
          o.fps = fps;
          if (package_paths) o.load.package_path = *package_paths;
          RunResult r;
          {
            py::gil_scoped_release release;
            const Scene scene = read_scene(path);
            r = run_scene(scene, o);
          }
          return py::make_tuple(r.report_json, r.output_dir, r.files);
        },
        py::arg("path"), py::arg("out_dir"), py::arg("video"), py::arg("plots"), py::arg("gif"), py::arg("frames"),
        py::arg("width"), py::arg("height"), py::arg("fps"), py::arg("package_paths"));
}

}  // namespace klimt::python
