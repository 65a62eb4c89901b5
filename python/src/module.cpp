// The extension module klimt._klimt: exceptions and the numpy helpers of common.hpp; the bindings
// live in model.cpp (Chain, Model, Data, kinematics, IK), dynamics.cpp (dynamics, planning),
// sim.cpp (World, Simulation) and render.cpp (render, Renderer, run_scene).
#include <sstream>

#include "common.hpp"
#include "klimt/error.hpp"
#include "klimt/sim.hpp"

namespace klimt::python {

std::string shape_string(const py::array& a) {
  std::ostringstream s;
  s << '(';
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

namespace {
std::string expected_shape(const std::vector<py::ssize_t>& shape) {
  std::ostringstream s;
  s << '(';
  for (std::size_t i = 0; i < shape.size(); ++i) {
    s << (i ? ", " : "");
    if (shape[i] < 0) s << 'N';
    else s << shape[i];
  }
  s << (shape.size() == 1 ? ",)" : ")");
  return s.str();
}
}  // namespace

Array array_arg(const py::handle& obj, const std::vector<py::ssize_t>& shape, const char* fn, const char* name,
                const std::string& why) {
  if (obj.is_none()) throw py::value_error(std::string(fn) + ": " + name + " is None, expected an array of shape " +
                                           expected_shape(shape));
  py::array raw = py::array::ensure(obj);
  if (!raw) throw py::value_error(std::string(fn) + ": " + name + " is not an array of numbers");
  const char kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b')
    throw py::value_error(std::string(fn) + ": " + name + " has dtype " + py::str(raw.dtype()).cast<std::string>() +
                          ", expected real numbers (float64)");
  bool ok = raw.ndim() == static_cast<py::ssize_t>(shape.size());
  for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || raw.shape(static_cast<py::ssize_t>(i)) == shape[i];
  if (!ok)
    throw py::value_error(std::string(fn) + ": " + name + " has shape " + shape_string(raw) + ", expected " +
                          expected_shape(shape) + (why.empty() ? "" : " (" + why + ")"));
  return Array::ensure(raw);
}

Array vector_arg(const py::handle& obj, py::ssize_t n, const char* fn, const char* name, const std::string& why) {
  return array_arg(obj, {n}, fn, name, why);
}

Eigen::Isometry3d pose_arg(const py::handle& obj, const char* fn, const char* name) {
  const Array a = array_arg(obj, {4, 4}, fn, name, "a homogeneous transform");
  Eigen::Isometry3d X;
  X.matrix() = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(a.data());
  return X;
}

std::string model_has(const Model& m, const char* what, int n) {
  return "the model '" + m.name + "' has " + what + " = " + std::to_string(n);
}

py::array readonly_view(const double* data, std::vector<py::ssize_t> shape, const py::handle& base) {
  py::array a(py::dtype::of<double>(), std::move(shape), {}, data, base);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::array owning_array(std::vector<double>&& v, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<double>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array(py::dtype::of<double>(), std::move(shape), {}, heap->data(), owner);
}

py::array owning_bytes(std::vector<std::uint8_t>&& v, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<std::uint8_t>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<std::uint8_t>*>(p); });
  return py::array(py::dtype::of<std::uint8_t>(), std::move(shape), {}, heap->data(), owner);
}

py::array pose_array(const Eigen::Isometry3d& X) {
  py::array_t<double> a({4, 4});
  auto r = a.mutable_unchecked<2>();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) r(i, j) = X.matrix()(i, j);
  return a;
}

void check_data(const ModelPtr& model, const PyData& data, const char* fn) {
  if (data.model != model)
    throw py::value_error(std::string(fn) + ": the Data was made for model '" + data.model->name +
                          "', not for this model '" + model->name + "' (make one with klimt.Data(model))");
}

}  // namespace klimt::python

PYBIND11_MODULE(_klimt, m) {
  namespace kp = klimt::python;
  m.doc() = "klimt: robot chains, kinematics, dynamics, planning, simulation (Bullet) and rendering (OSMesa).";
  static pybind11::exception<klimt::Error> error(m, "Error", PyExc_RuntimeError);
  error.doc() = "Bad input to klimt (files, names, values); the message names the file, element and value.";
  static pybind11::exception<klimt::sim::DivergenceError> divergence(m, "DivergenceError", error.ptr());
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const klimt::sim::DivergenceError& e) {
      divergence(e.what());
    } catch (const klimt::Error& e) {
      error(e.what());
    }
  });
  kp::bind_model(m);
  kp::bind_dynamics(m);
  kp::bind_sim(m);
  kp::bind_render(m);
}
