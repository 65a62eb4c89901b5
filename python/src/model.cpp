// Chain, Model, Data, forward kinematics, Jacobians and inverse kinematics.
#include <cmath>

#include "common.hpp"
#include "klimt/chain.hpp"
#include "klimt/error.hpp"
#include "klimt/ik.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"

namespace klimt::python {
namespace {

LoadOptions load_options(const std::optional<std::vector<std::string>>& package_paths) {
  LoadOptions o;
  if (package_paths) o.package_path = *package_paths;
  return o;
}

ModelPtr compile_shared(const Chain& chain) { return std::make_shared<Model>(compile(chain)); }

py::dict classification_dict(const Classification& c) {
  py::dict d;
  d["true"] = c.is_true;
  d["connected"] = c.connected;
  d["simple"] = c.simple;
  d["open"] = c.open;
  d["closed"] = c.closed;
  d["partly_closed"] = c.partly_closed;
  return d;
}

// Limits of the independent coordinates (floating joints: infinite).
Eigen::VectorXd coordinate_limits(const Model& m, bool upper) {
  Eigen::VectorXd out = Eigen::VectorXd::Constant(m.nq, upper ? kInf : -kInf);
  for (int j : m.independent) {
    const JointInfo& ji = m.joints[static_cast<std::size_t>(j)];
    if (ji.nq == 1) out[ji.iq] = upper ? ji.upper : ji.lower;
  }
  return out;
}

std::vector<std::string> independent_names(const Model& m) {
  std::vector<std::string> out;
  for (int j : m.independent) out.push_back(m.joints[static_cast<std::size_t>(j)].name);
  return out;
}

Array q_arg(const Model& m, const py::object& q, const char* fn, const char* name = "q") {
  return vector_arg(q, m.nq, fn, name, model_has(m, "nq", m.nq));
}

Expressed parse_expressed(const std::string& s) {
  if (s == "world") return Expressed::World;
  if (s == "local") return Expressed::Local;
  throw py::value_error("jacobian: expressed is '" + s + "', expected 'world' or 'local'");
}

NullSpace parse_null_space(const std::string& s) {
  if (s == "none") return NullSpace::None;
  if (s == "seed") return NullSpace::Seed;
  if (s == "mid-range") return NullSpace::MidRange;
  throw py::value_error("ik: null_space is '" + s + "', expected 'none', 'seed' or 'mid-range'");
}

IkOptions ik_options(double tolerance_position, double tolerance_orientation, int max_iterations, double time_budget,
                     int max_restarts, unsigned random_seed, const std::string& null_space, double null_space_gain) {
  IkOptions o;
  o.tolerance_position = tolerance_position;
  o.tolerance_orientation = tolerance_orientation;
  o.max_iterations = max_iterations;
  o.time_budget = time_budget;
  o.max_restarts = max_restarts;
  o.seed = random_seed;
  o.null_space = parse_null_space(null_space);
  o.null_space_gain = null_space_gain;
  return o;
}

/// Results of ik_many: arrays over the N targets.
struct IkBatch {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> q;
  Eigen::Array<bool, Eigen::Dynamic, 1> success;
  Eigen::VectorXd pos_error, rot_error;
  Eigen::VectorXi iterations;
  std::vector<std::string> status, reason;
};

const char* kIkDoc = R"doc(ik(model, frame, target, seed=None, *, position_only=False, tolerance_position=1e-6,
   tolerance_orientation=1e-5, max_iterations=200, time_budget=0.005, max_restarts=1000,
   random_seed=1, null_space='none', null_space_gain=0.1) -> IkResult

Inverse kinematics of one frame (a link or end-effector name) to `target`, a 4x4 world pose:
damped least squares with joint limits and random restarts within `time_budget` seconds.
`seed` (nq,) defaults to model.q_initial. null_space: 'none', 'seed' or 'mid-range' (redundant arms).
Never raises for an unreachable target: the best approximation comes back with success False,
a status ('solved', 'out-of-time', 'iteration-limit') and a reason. Releases the GIL.)doc";

void bind_chain(py::module_& m) {
  py::class_<Chain>(m, "Chain", "A robot as the paper's chain: bases, links, end effectors; editable by name.")
      .def_readonly("name", &Chain::name)
      .def_readonly("source", &Chain::source)
      .def_property_readonly("link_names",
                             [](const Chain& c) {
                               std::vector<std::string> n;
                               for (const auto& l : c.links) n.push_back(l.name);
                               return n;
                             })
      .def_property_readonly("base_names",
                             [](const Chain& c) {
                               std::vector<std::string> n;
                               for (const auto& b : c.bases) n.push_back(b.name);
                               return n;
                             })
      .def_property_readonly("end_effector_names",
                             [](const Chain& c) {
                               std::vector<std::string> n;
                               for (const auto& e : c.end_effectors) n.push_back(e.name);
                               return n;
                             })
      .def_property_readonly("mounts",
                             [](const Chain& c) {
                               std::vector<std::string> n;
                               for (const auto& r : c.mounts) n.push_back(r.guest);
                               return n;
                             }, "Names of the guests mounted on this chain (for separate()).")
      .def("mount", [](const Chain& host, const std::string& rtcp, const Chain& guest) { return mount(host, rtcp, guest); },
           py::arg("rtcp"), py::arg("guest"),
           "A new chain: `guest` mounted on this chain's RTCP `rtcp` (clashing guest names get the prefix 'GUEST/').")
      .def("separate", [](const Chain& c, const std::string& guest) { return separate(c, guest); }, py::arg("guest"),
           "Undoes a mount: (host, guest), equal to the chains given to mount().")
      .def("classify", [](const Chain& c) { return classification_dict(classify(c)); },
           "Definition 3: dict of true, connected, simple, open, closed, partly_closed.")
      .def("compile", &compile_shared, "Validates the chain and compiles it into a Model (klimt.Error when invalid).")
      .def("to_yaml", [](const Chain& c) { return write_yaml_robot(c); }, "The chain as klimt YAML text.")
      .def("to_urdf", [](const Chain& c) { return write_urdf(c); }, "The chain as URDF text (klimt.Error where URDF cannot say it).")
      .def("save", [](const Chain& c, const std::string& path) { save_robot(c, path); }, py::arg("path"),
           "Writes the chain by extension (.urdf or .yaml), atomically.")
      .def("__repr__", [](const Chain& c) {
        return "<klimt.Chain '" + c.name + "': " + std::to_string(c.links.size()) + " links, " +
               std::to_string(c.end_effectors.size()) + " end effectors>";
      });
  m.def("load_chain",
        [](const std::string& path, const std::optional<std::vector<std::string>>& package_paths) {
          return load_robot(path, load_options(package_paths));
        },
        py::arg("path"), py::arg("package_paths") = py::none(),
        "Reads a robot file (.urdf/.xml as URDF, .yaml/.yml as klimt YAML) into a Chain. `package_paths`: folders "
        "searched for package:// URIs (before KLIMT_PACKAGE_PATH).");
  m.def("mount", [](const Chain& host, const std::string& rtcp, const Chain& guest) { return mount(host, rtcp, guest); },
        py::arg("host"), py::arg("rtcp"), py::arg("guest"), "`guest` mounted on the RTCP `rtcp` of `host`.");

}

void bind_model_class(py::module_& m) {
  py::class_<Model, std::shared_ptr<Model>>(m, "Model",
                                            "A compiled robot: immutable, index-based. Make one with klimt.load_model.")
      .def_readonly("name", &Model::name)
      .def_readonly("source", &Model::source)
      .def_readonly("nq", &Model::nq, "Independent coordinates (what q holds).")
      .def_readonly("nv", &Model::nv, "Independent velocities.")
      .def_readonly("nq_all", &Model::nq_all, "All coordinates, dependent joints included (Data.q_all).")
      .def_readonly("nv_all", &Model::nv_all)
      .def_property_readonly("joint_names", &independent_names,
                             "Names of the independent joints, in the order of q.")
      .def_property_readonly("all_joint_names",
                             [](const Model& mo) {
                               std::vector<std::string> n;
                               for (const auto& j : mo.joints) n.push_back(j.name);
                               return n;
                             }, "Every joint with a coordinate (dependent ones included), in the order of q_all.")
      .def_property_readonly("link_names",
                             [](const Model& mo) {
                               std::vector<std::string> n;
                               for (const auto& b : mo.bodies) n.push_back(b.name);
                               return n;
                             }, "Bodies (links) in topological order.")
      .def_property_readonly("frame_names",
                             [](const Model& mo) {
                               std::vector<std::string> n;
                               for (const auto& f : mo.frames) n.push_back(f.name);
                               return n;
                             }, "End effectors (RTCPs and VTCPs).")
      .def_property_readonly("lower", [](const Model& mo) { return coordinate_limits(mo, false); },
                             "Lower limits of q (copy; -inf where there is none).")
      .def_property_readonly("upper", [](const Model& mo) { return coordinate_limits(mo, true); },
                             "Upper limits of q (copy; inf where there is none).")
      .def_property_readonly("q_initial", [](const Model& mo) { return Eigen::VectorXd(mo.q_initial); },
                             "The initial joint values (j_value) of q (copy).")
      .def_property_readonly("classification", [](const Model& mo) { return classification_dict(mo.classification); })
      .def("__repr__", [](const Model& mo) {
        return "<klimt.Model '" + mo.name + "': nq=" + std::to_string(mo.nq) + ", nv=" + std::to_string(mo.nv) + ", " +
               std::to_string(mo.bodies.size()) + " links>";
      });
  m.def("load_model",
        [](const std::string& path, const std::optional<std::vector<std::string>>& package_paths) {
          return compile_shared(load_robot(path, load_options(package_paths)));
        },
        py::arg("path"), py::arg("package_paths") = py::none(),
        "Loads and compiles a robot file (.urdf, .yaml) into a Model. Raises klimt.Error naming the file, line and "
        "element for bad input.");

}

void bind_kinematics(py::module_& m) {
  py::class_<PyData>(m, "Data", "The mutable buffers of one evaluation of a Model (one per thread); keeps its Model alive.")
      .def(py::init([](const ModelPtr& mo) { return new PyData(mo); }), py::arg("model"))
      .def_property_readonly("model", [](const PyData& d) { return d.model; })
      .def_property_readonly("q_all",
                             [](py::object self) {
                               const PyData& d = self.cast<const PyData&>();
                               return readonly_view(d.data.q_all.data(), {d.data.q_all.size()}, self);
                             },
                             "All coordinates after the last fk (nq_all,): a read-only view into the Data, no copy; "
                             "it changes with the next fk.")
      .def("frame_pose",
           [](const PyData& d, const std::string& name) {
             return pose_array(frame_pose(d.data, require_frame(*d.model, name)));
           },
           py::arg("name"), "World pose (4x4 copy) of a link or end effector after fk().")
      .def("body_poses",
           [](const PyData& d) {
             std::vector<double> v;
             v.reserve(d.data.X_WB.size() * 16);
             for (const auto& X : d.data.X_WB)
               for (int i = 0; i < 4; ++i)
                 for (int j = 0; j < 4; ++j) v.push_back(X.matrix()(i, j));
             return owning_array(std::move(v), {static_cast<py::ssize_t>(d.data.X_WB.size()), 4, 4});
           },
           "World poses of every link after fk(), (nlinks, 4, 4) copy, in Model.link_names order.");

  m.def("fk",
        [](const ModelPtr& mo, PyData& d, const py::object& q) {
          check_data(mo, d, "fk");
          const Array qa = q_arg(*mo, q, "fk");
          fk(*mo, d.data, as_vector(qa));
        },
        py::arg("model"), py::arg("data"), py::arg("q"),
        "Forward kinematics into `data`: world poses of every link and end effector (read them with "
        "data.frame_pose(name)). q: (nq,).");
  m.def("jacobian",
        [](const ModelPtr& mo, PyData& d, const py::object& q, const std::string& frame, const std::string& expressed) {
          check_data(mo, d, "jacobian");
          const Array qa = q_arg(*mo, q, "jacobian");
          const FrameId f = require_frame(*mo, frame);
          const Expressed e = parse_expressed(expressed);
          fk(*mo, d.data, as_vector(qa));
          Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, mo->nv);
          jacobian(*mo, d.data, f, e, J);
          return Eigen::MatrixXd(J);
        },
        py::arg("model"), py::arg("data"), py::arg("q"), py::arg("frame"), py::arg("expressed") = "world",
        "Geometric Jacobian (6, nv) of `frame` at q (runs fk): rows 0-2 linear velocity of its origin, rows 3-5 "
        "angular velocity, in 'world' or 'local' axes. A new array.");
  m.def("fk_many",
        [](const ModelPtr& mo, const std::string& frame, const py::object& Q) {
          const Array qa = array_arg(Q, {-1, mo->nq}, "fk_many", "Q", model_has(*mo, "nq", mo->nq));
          const FrameId f = require_frame(*mo, frame);
          const py::ssize_t n = qa.shape(0);
          std::vector<double> out(static_cast<std::size_t>(n) * 16);
          {
            py::gil_scoped_release release;
            Data d(*mo);
            for (py::ssize_t i = 0; i < n; ++i) {
              fk(*mo, d, Eigen::Map<const Eigen::VectorXd>(qa.data() + i * mo->nq, mo->nq));
              Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(out.data() + i * 16) = frame_pose(d, f).matrix();
            }
          }
          return owning_array(std::move(out), {n, 4, 4});
        },
        py::arg("model"), py::arg("frame"), py::arg("Q"),
        "World poses of `frame` for each row of Q (N, nq): (N, 4, 4), computed in C++ without the GIL.");
  m.def("jacobian_many",
        [](const ModelPtr& mo, const std::string& frame, const py::object& Q, const std::string& expressed) {
          const Array qa = array_arg(Q, {-1, mo->nq}, "jacobian_many", "Q", model_has(*mo, "nq", mo->nq));
          const FrameId f = require_frame(*mo, frame);
          const Expressed e = parse_expressed(expressed);
          const py::ssize_t n = qa.shape(0), nv = mo->nv;
          std::vector<double> out(static_cast<std::size_t>(n * 6 * nv));
          {
            py::gil_scoped_release release;
            Data d(*mo);
            Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, nv);
            for (py::ssize_t i = 0; i < n; ++i) {
              fk(*mo, d, Eigen::Map<const Eigen::VectorXd>(qa.data() + i * mo->nq, mo->nq));
              jacobian(*mo, d, f, e, J);
              Eigen::Map<Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>>(out.data() + i * 6 * nv, 6, nv) = J;
            }
          }
          return owning_array(std::move(out), {n, 6, nv});
        },
        py::arg("model"), py::arg("frame"), py::arg("Q"), py::arg("expressed") = "world",
        "Jacobians (N, 6, nv) of `frame` for each row of Q (N, nq), in C++ without the GIL.");

}

void bind_ik(py::module_& m) {
  py::class_<IkResult>(m, "IkResult", "The outcome of klimt.ik.")
      .def_readonly("q", &IkResult::q, "Independent coordinates (nq,), always inside the limits.")
      .def_readonly("success", &IkResult::success)
      .def_readonly("pos_error", &IkResult::pos_error, "m, worst target")
      .def_readonly("rot_error", &IkResult::rot_error, "rad, worst target")
      .def_readonly("iterations", &IkResult::iterations)
      .def_readonly("restarts", &IkResult::restarts)
      .def_readonly("time_us", &IkResult::time_us)
      .def_property_readonly("status", [](const IkResult& r) { return std::string(to_string(r.status)); },
                             "'solved', 'out-of-time' or 'iteration-limit'")
      .def_readonly("reason", &IkResult::reason, "Why not, in words, when not successful.")
      .def("__bool__", [](const IkResult& r) { return r.success; })
      .def("__repr__", [](const IkResult& r) {
        return std::string("<klimt.IkResult ") + to_string(r.status) + ", pos_error " + format_number(r.pos_error) +
               ", rot_error " + format_number(r.rot_error) + ", " + std::to_string(r.iterations) + " iterations>";
      });
  m.def("ik",
        [](const ModelPtr& mo, const std::string& frame, const py::object& target, const py::object& seed,
           bool position_only, double tp, double to, int it, double tb, int rs, unsigned rseed, const std::string& ns,
           double nsg) {
          IkTarget t;
          t.frame = require_frame(*mo, frame);
          t.X_WT = pose_arg(target, "ik", "target");
          t.position_only = position_only;
          const Eigen::VectorXd s =
              seed.is_none() ? mo->q_initial : Eigen::VectorXd(as_vector(q_arg(*mo, seed, "ik", "seed")));
          const IkOptions o = ik_options(tp, to, it, tb, rs, rseed, ns, nsg);
          py::gil_scoped_release release;
          IkSolver solver(*mo);
          return solver.solve({t}, s, o);
        },
        kIkDoc, py::arg("model"), py::arg("frame"), py::arg("target"), py::arg("seed") = py::none(), py::kw_only(),
        py::arg("position_only") = false, py::arg("tolerance_position") = 1e-6, py::arg("tolerance_orientation") = 1e-5,
        py::arg("max_iterations") = 200, py::arg("time_budget") = 0.005, py::arg("max_restarts") = 1000,
        py::arg("random_seed") = 1u, py::arg("null_space") = "none", py::arg("null_space_gain") = 0.1);

  py::class_<IkBatch>(m, "IkBatch", "The outcomes of klimt.ik_many, as arrays over the N targets.")
      .def_readonly("q", &IkBatch::q, "(N, nq)")
      .def_readonly("success", &IkBatch::success, "(N,) bool")
      .def_readonly("pos_error", &IkBatch::pos_error, "(N,) m")
      .def_readonly("rot_error", &IkBatch::rot_error, "(N,) rad")
      .def_readonly("iterations", &IkBatch::iterations, "(N,)")
      .def_readonly("status", &IkBatch::status, "list of N strings")
      .def_readonly("reason", &IkBatch::reason, "list of N strings ('' when solved)")
      .def("__len__", [](const IkBatch& b) { return b.status.size(); });
  m.def("ik_many",
        [](const ModelPtr& mo, const std::string& frame, const py::object& targets, const py::object& seeds,
           bool warm_start, bool position_only, double tp, double to, int it, double tb, int rs, unsigned rseed,
           const std::string& ns, double nsg) {
          const Array ta = array_arg(targets, {-1, 4, 4}, "ik_many", "targets", "N homogeneous transforms");
          const py::ssize_t n = ta.shape(0);
          Array sa;
          const bool have_seeds = !seeds.is_none();
          if (have_seeds) sa = array_arg(seeds, {n, mo->nq}, "ik_many", "seeds", "one seed per target, nq = " + std::to_string(mo->nq));
          const FrameId f = require_frame(*mo, frame);
          const IkOptions o = ik_options(tp, to, it, tb, rs, rseed, ns, nsg);
          IkBatch b;
          b.q.resize(n, mo->nq);
          b.success.resize(n);
          b.pos_error.resize(n);
          b.rot_error.resize(n);
          b.iterations.resize(n);
          {
            py::gil_scoped_release release;
            IkSolver solver(*mo);
            std::vector<IkTarget> t(1);
            t[0].frame = f;
            t[0].position_only = position_only;
            Eigen::VectorXd seed = mo->q_initial;
            for (py::ssize_t i = 0; i < n; ++i) {
              t[0].X_WT.matrix() = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(ta.data() + i * 16);
              if (have_seeds) seed = Eigen::Map<const Eigen::VectorXd>(sa.data() + i * mo->nq, mo->nq);
              IkResult r = solver.solve(t, seed, o);
              b.q.row(i) = r.q.transpose();
              b.success[i] = r.success;
              b.pos_error[i] = r.pos_error;
              b.rot_error[i] = r.rot_error;
              b.iterations[i] = r.iterations;
              b.status.emplace_back(to_string(r.status));
              b.reason.push_back(std::move(r.reason));
              if (warm_start && !have_seeds) seed = r.q;
            }
          }
          return b;
        },
        "ik_many(model, frame, targets, seeds=None, *, warm_start=False, ...same options as ik) -> IkBatch\n\n"
        "Solves each of targets (N, 4, 4) in C++ without the GIL, from seeds (N, nq) or model.q_initial; "
        "warm_start: each solve starts from the previous solution (paths).",
        py::arg("model"), py::arg("frame"), py::arg("targets"), py::arg("seeds") = py::none(), py::kw_only(),
        py::arg("warm_start") = false, py::arg("position_only") = false, py::arg("tolerance_position") = 1e-6,
        py::arg("tolerance_orientation") = 1e-5, py::arg("max_iterations") = 200, py::arg("time_budget") = 0.005,
        py::arg("max_restarts") = 1000, py::arg("random_seed") = 1u, py::arg("null_space") = "none",
        py::arg("null_space_gain") = 0.1);
}

}  // namespace

void bind_model(py::module_& m) {
  bind_chain(m);
  bind_model_class(m);
  bind_kinematics(m);
  bind_ik(m);
}

}  // namespace klimt::python
