// Rigid-body dynamics (RNEA, CRBA, forward dynamics) and the planning of programs.
#include "common.hpp"
#include "klimt/dynamics.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/trajectory.hpp"
#include "py_trajectory.hpp"

namespace klimt::python {
namespace {

Array nv_arg(const Model& m, const py::object& x, const char* fn, const char* name) {
  return vector_arg(x, m.nv, fn, name, model_has(m, "nv", m.nv));
}
Array nq_arg(const Model& m, const py::object& x, const char* fn, const char* name) {
  return vector_arg(x, m.nq, fn, name, model_has(m, "nq", m.nq));
}
Eigen::Vector3d gravity_arg(const py::object& g, const char* fn) {
  if (g.is_none()) return kGravity;
  return as_vector(vector_arg(g, 3, fn, "gravity"));
}

ProfileKind parse_profile(const std::string& s) {
  if (s == "trapezoidal") return ProfileKind::Trapezoidal;
  if (s == "double-s") return ProfileKind::DoubleS;
  if (s == "quintic") return ProfileKind::Quintic;
  throw py::value_error("plan: profile is '" + s + "', expected 'trapezoidal', 'double-s' or 'quintic'");
}

}  // namespace

void bind_dynamics(py::module_& m) {
  m.def("rnea",
        [](const ModelPtr& mo, PyData& d, const py::object& q, const py::object& v, const py::object& a,
           const py::object& gravity) {
          check_data(mo, d, "rnea");
          const Array qa = nq_arg(*mo, q, "rnea", "q"), va = nv_arg(*mo, v, "rnea", "v"), aa = nv_arg(*mo, a, "rnea", "a");
          Eigen::VectorXd tau(mo->nv);
          rnea(*mo, d.data, as_vector(qa), as_vector(va), as_vector(aa), tau, gravity_arg(gravity, "rnea"));
          return tau;
        },
        py::arg("model"), py::arg("data"), py::arg("q"), py::arg("v"), py::arg("a"), py::arg("gravity") = py::none(),
        "Inverse dynamics (RNEA): joint forces tau (nv,) for accelerations a at (q, v); gravity (3,) defaults to "
        "(0, 0, -9.80665). A new array.");
  m.def("crba",
        [](const ModelPtr& mo, PyData& d, const py::object& q) {
          check_data(mo, d, "crba");
          const Array qa = nq_arg(*mo, q, "crba", "q");
          Eigen::MatrixXd M(mo->nv, mo->nv);
          crba(*mo, d.data, as_vector(qa), M);
          return M;
        },
        py::arg("model"), py::arg("data"), py::arg("q"), "Joint-space mass matrix M(q) (nv, nv) by CRBA. A new array.");
  m.def("nonlinear_effects",
        [](const ModelPtr& mo, PyData& d, const py::object& q, const py::object& v, const py::object& gravity) {
          check_data(mo, d, "nonlinear_effects");
          const Array qa = nq_arg(*mo, q, "nonlinear_effects", "q"), va = nv_arg(*mo, v, "nonlinear_effects", "v");
          Eigen::VectorXd h(mo->nv);
          nonlinear_effects(*mo, d.data, as_vector(qa), as_vector(va), h, gravity_arg(gravity, "nonlinear_effects"));
          return h;
        },
        py::arg("model"), py::arg("data"), py::arg("q"), py::arg("v"), py::arg("gravity") = py::none(),
        "h(q, v) = C(q, v) v + g(q) (nv,): RNEA with zero acceleration. A new array.");
  const auto aba = [](const ModelPtr& mo, PyData& d, const py::object& q, const py::object& v, const py::object& tau,
                      const py::object& gravity) {
    check_data(mo, d, "aba");
    const Array qa = nq_arg(*mo, q, "aba", "q"), va = nv_arg(*mo, v, "aba", "v"), ta = nv_arg(*mo, tau, "aba", "tau");
    Eigen::VectorXd a(mo->nv);
    forward_dynamics(*mo, d.data, as_vector(qa), as_vector(va), as_vector(ta), a, gravity_arg(gravity, "aba"));
    return a;
  };
  const char* aba_doc =
      "Forward dynamics: accelerations a (nv,) = M^-1 (tau - h) at (q, v) (klimt's forward_dynamics: a Cholesky "
      "solve of M). A new array.";
  m.def("aba", aba, py::arg("model"), py::arg("data"), py::arg("q"), py::arg("v"), py::arg("tau"),
        py::arg("gravity") = py::none(), aba_doc);
  m.def("forward_dynamics", aba, py::arg("model"), py::arg("data"), py::arg("q"), py::arg("v"), py::arg("tau"),
        py::arg("gravity") = py::none(), aba_doc);

  // ---- Planning ------------------------------------------------------------------------------
  py::class_<PyTrajectory, std::shared_ptr<PyTrajectory>>(
      m, "Trajectory", "A planned program: independent coordinates over time. Keeps its Model alive.")
      .def_property_readonly("duration", [](const PyTrajectory& t) { return t.trajectory.duration(); }, "s")
      .def_property_readonly("model", [](const PyTrajectory& t) { return t.model; })
      .def_property_readonly("start", [](const PyTrajectory& t) { return Eigen::VectorXd(t.trajectory.start()); },
                             "q at t = 0 (copy).")
      .def_property_readonly("spans",
                             [](const PyTrajectory& t) {
                               py::list out;
                               for (const auto& s : t.trajectory.spans()) out.append(py::make_tuple(s.label, s.start, s.duration));
                               return out;
                             },
                             "(label, start, duration) of each motion.")
      .def("sample",
           [](PyTrajectory& t, double time) {
             const int n = t.model->nq;
             Eigen::VectorXd q(n), v(n), a(n);
             std::lock_guard<std::mutex> lock(t.mutex);
             t.trajectory.sample(time, q, v, a);
             return py::make_tuple(q, v, a);
           },
           py::arg("t"), "(q, qd, qdd) at time t, each (nq,), new arrays; held at the ends outside [0, duration].")
      .def("sample_many",
           [](PyTrajectory& t, const py::object& ts) {
             const Array ta = array_arg(ts, {-1}, "Trajectory.sample_many", "ts");
             const py::ssize_t n = ta.shape(0), nq = t.model->nq;
             using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
             Rows Q(n, nq), V(n, nq), A(n, nq);
             {
               py::gil_scoped_release release;
               std::lock_guard<std::mutex> lock(t.mutex);
               Eigen::VectorXd q(nq), v(nq), a(nq);
               for (py::ssize_t i = 0; i < n; ++i) {
                 t.trajectory.sample(ta.data()[i], q, v, a);
                 Q.row(i) = q.transpose();
                 V.row(i) = v.transpose();
                 A.row(i) = a.transpose();
               }
             }
             return py::make_tuple(Q, V, A);
           },
           py::arg("ts"), "(Q, QD, QDD), each (N, nq), at the times ts (N,): new arrays, computed without the GIL.")
      .def("joint_trajectory",
           [](PyTrajectory& t, double rate) {
             JointTrajectory jt;
             {
               py::gil_scoped_release release;
               std::lock_guard<std::mutex> lock(t.mutex);
               jt = sample_joint_trajectory(*t.model, t.trajectory, rate);
             }
             const auto n = static_cast<py::ssize_t>(jt.points.size()), nj = static_cast<py::ssize_t>(jt.joint_names.size());
             std::vector<double> time, pos, vel, acc;
             for (const auto& p : jt.points) {
               time.push_back(p.time_from_start);
               pos.insert(pos.end(), p.positions.begin(), p.positions.end());
               vel.insert(vel.end(), p.velocities.begin(), p.velocities.end());
               acc.insert(acc.end(), p.accelerations.begin(), p.accelerations.end());
             }
             py::dict out;
             out["joint_names"] = jt.joint_names;
             out["t"] = owning_array(std::move(time), {n});
             out["positions"] = owning_array(std::move(pos), {n, nj});
             out["velocities"] = owning_array(std::move(vel), {n, nj});
             out["accelerations"] = owning_array(std::move(acc), {n, nj});
             return out;
           },
           py::arg("rate") = 100.0,
           "Sampled at `rate` Hz like `klimt plan --json` (ROS's JointTrajectory): every joint, dependent ones "
           "included; dict of joint_names, t (N,), positions, velocities, accelerations (N, joints).")
      .def("__repr__", [](const PyTrajectory& t) {
        return "<klimt.Trajectory " + format_number(t.trajectory.duration()) + " s, " +
               std::to_string(t.trajectory.spans().size()) + " motions>";
      });
  m.def("_plan",
        [](const ModelPtr& mo, const std::string& text, const std::string& source, const py::object& q_start,
           const std::string& frame, double rate, const std::string& profile) {
          const Eigen::VectorXd q0 =
              q_start.is_none() ? mo->q_initial : Eigen::VectorXd(as_vector(nq_arg(*mo, q_start, "plan", "q_start")));
          PlanOptions o;
          o.frame = frame;
          o.rate = rate;
          o.profile = parse_profile(profile);
          py::gil_scoped_release release;
          const std::vector<Motion> motions = read_program(text, source, *mo);
          return std::make_shared<PyTrajectory>(mo, plan(*mo, motions, q0, o));
        },
        py::arg("model"), py::arg("text"), py::arg("source"), py::arg("q_start"), py::arg("frame"), py::arg("rate"),
        py::arg("profile"));
}

}  // namespace klimt::python
