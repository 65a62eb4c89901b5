// Shared pieces of the Python bindings: the owning wrappers (every object keeps its Model alive
// through a shared_ptr, since the C++ classes hold `const Model&`), numpy argument checks and
// numpy results.
#pragma once
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "klimt/model.hpp"

namespace klimt::python {

namespace py = pybind11;
using ModelPtr = std::shared_ptr<Model>;  // const by convention: a Model is immutable
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A Data with the Model it was made for.
struct PyData {
  explicit PyData(ModelPtr m) : model(std::move(m)), data(*model) {}
  ModelPtr model;
  Data data;
};

/// "(6,)" / "(3, 4)".
std::string shape_string(const py::array& a);

/// `obj` as a C-contiguous float64 array of exactly `shape` (-1: any extent). Raises ValueError
/// "FN: NAME has shape (5,), expected (6,) (WHY)" or names a dtype that is not a real number.
Array array_arg(const py::handle& obj, const std::vector<py::ssize_t>& shape, const char* fn, const char* name,
                const std::string& why = {});
/// A vector of n entries; `why` as "the model 'panda' has nq = 6".
Array vector_arg(const py::handle& obj, py::ssize_t n, const char* fn, const char* name, const std::string& why = {});
/// A 4x4 homogeneous transform.
Eigen::Isometry3d pose_arg(const py::handle& obj, const char* fn, const char* name);
/// "the model 'NAME' has nq = N" for messages.
std::string model_has(const Model& m, const char* what, int n);

inline Eigen::Map<const Eigen::VectorXd> as_vector(const Array& a) { return {a.data(), a.size()}; }

/// A read-only numpy view of memory owned by `base` (kept alive by the array).
py::array readonly_view(const double* data, std::vector<py::ssize_t> shape, const py::handle& base);
/// A new array that owns `v` (moved, not copied).
py::array owning_array(std::vector<double>&& v, std::vector<py::ssize_t> shape);
py::array owning_bytes(std::vector<std::uint8_t>&& v, std::vector<py::ssize_t> shape);
/// A copy of a pose as a 4x4 array.
py::array pose_array(const Eigen::Isometry3d& X);

/// Raises ValueError unless `data` belongs to `model`.
void check_data(const ModelPtr& model, const PyData& data, const char* fn);

// The parts of the module, one file each.
void bind_model(py::module_& m);
void bind_dynamics(py::module_& m);
void bind_sim(py::module_& m);
void bind_render(py::module_& m);

}  // namespace klimt::python
