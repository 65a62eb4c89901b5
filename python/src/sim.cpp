// The Bullet world and the controlled simulation.
#include "common.hpp"
#include "klimt/error.hpp"
#include "klimt/sim.hpp"
#include "py_trajectory.hpp"

namespace klimt::python {
namespace {

/// A World with its Model. The mutex serialises the calls that run without the GIL, so two
/// Python threads cannot step one world at once (two worlds step in parallel).
struct PyWorld {
  ModelPtr model;
  std::unique_ptr<sim::World> world;
  std::mutex mutex;
};

/// A Simulation with the World (and so the Model) it steps and the trajectory it follows.
struct PySimulation {
  std::shared_ptr<PyWorld> world;
  std::shared_ptr<PyTrajectory> trajectory;
  std::unique_ptr<sim::Simulation> simulation;
};

int object_arg(const sim::World& w, const py::object& obj) {
  if (py::isinstance<py::str>(obj)) {
    const std::string name = obj.cast<std::string>();
    const int i = w.object_index(name);
    if (i < 0) {
      std::vector<std::string> names;
      for (int k = 0; k < w.object_count(); ++k) names.push_back(w.object(k).name);
      throw Error(unknown_name("object", name, names));
    }
    return i;
  }
  return obj.cast<int>();
}

py::list contacts_list(const std::vector<sim::Contact>& contacts) {
  py::list out;
  for (const auto& c : contacts) {
    py::dict d;
    d["body_a"] = c.body_a;
    d["body_b"] = c.body_b;
    d["point"] = Eigen::Vector3d(c.point);
    d["normal"] = Eigen::Vector3d(c.normal);
    d["normal_force"] = c.normal_force;
    out.append(d);
  }
  return out;
}

py::array rows(const std::vector<Eigen::VectorXd>& v, py::ssize_t width) {
  std::vector<double> flat;
  flat.reserve(v.size() * static_cast<std::size_t>(width));
  for (const auto& x : v) flat.insert(flat.end(), x.data(), x.data() + x.size());
  return owning_array(std::move(flat), {static_cast<py::ssize_t>(v.size()), width});
}

const char* kWorldDoc = R"doc(World(model, dt=0.001, ground=True, *, integrator='euler', gravity=None, joint_damping=None,
      self_collision=True, ground_height=0.0, ground_friction=0.8, solver_iterations=100)

A Bullet world holding the robot as one multibody, a ground plane and objects. joint_damping
(N m s/rad) replaces every joint's own damping from the robot file; None keeps them. Keeps its Model
alive. Commands are in independent coordinates (q: nq, v and tau: nv).)doc";

void bind_world(py::module_& m) {
  py::class_<PyWorld, std::shared_ptr<PyWorld>>(m, "World", kWorldDoc)
      .def(py::init([](const ModelPtr& mo, double dt, bool ground, const std::string& integrator,
                       const py::object& gravity, const py::object& joint_damping, bool self_collision, double ground_height,
                       double ground_friction, int solver_iterations) {
             sim::WorldOptions o;
             o.dt = dt;
             o.ground = ground;
             o.integrator = sim::parse_integrator(integrator);
             if (!gravity.is_none()) o.gravity = as_vector(vector_arg(gravity, 3, "World", "gravity"));
             if (!joint_damping.is_none()) o.joint_damping = joint_damping.cast<double>();
             o.self_collision = self_collision;
             o.ground_height = ground_height;
             o.ground_friction = ground_friction;
             o.solver_iterations = solver_iterations;
             auto w = std::make_shared<PyWorld>();
             w->model = mo;
             w->world = std::make_unique<sim::World>(*mo, o);
             return w;
           }),
           py::arg("model"), py::arg("dt") = 1e-3, py::arg("ground") = true, py::kw_only(),
           py::arg("integrator") = "euler", py::arg("gravity") = py::none(), py::arg("joint_damping") = py::none(),
           py::arg("self_collision") = true, py::arg("ground_height") = 0.0, py::arg("ground_friction") = 0.8,
           py::arg("solver_iterations") = 100)
      .def_property_readonly("model", [](const PyWorld& w) { return w.model; })
      .def_property_readonly("dt", [](const PyWorld& w) { return w.world->options().dt; })
      .def("set_state",
           [](PyWorld& w, const py::object& q, const py::object& v) {
             const Model& mo = *w.model;
             const Array qa = vector_arg(q, mo.nq, "World.set_state", "q", model_has(mo, "nq", mo.nq));
             const Eigen::VectorXd va = v.is_none() ? Eigen::VectorXd::Zero(mo.nv)
                                                    : Eigen::VectorXd(as_vector(vector_arg(
                                                          v, mo.nv, "World.set_state", "v", model_has(mo, "nv", mo.nv))));
             std::lock_guard<std::mutex> lock(w.mutex);
             w.world->set_state(as_vector(qa), va);
           },
           py::arg("q"), py::arg("v") = py::none(),
           "Sets positions q (nq,) and velocities v (nv,; default zero); dependent joints follow their couplings.")
      .def("set_torque",
           [](PyWorld& w, const py::object& tau) {
             const Array ta = vector_arg(tau, w.model->nv, "World.set_torque", "tau", model_has(*w.model, "nv", w.model->nv));
             std::lock_guard<std::mutex> lock(w.mutex);
             w.world->set_torque(as_vector(ta));
           },
           py::arg("tau"), "Joint forces (nv,) applied in the following steps.")
      .def("step",
           [](PyWorld& w, long n, const py::object& tau) {
             if (n < 0) throw py::value_error("World.step: n is " + std::to_string(n) + ", expected n >= 0");
             Array ta;
             if (!tau.is_none()) ta = vector_arg(tau, w.model->nv, "World.step", "tau", model_has(*w.model, "nv", w.model->nv));
             const bool have_tau = !tau.is_none();
             py::gil_scoped_release release;
             std::lock_guard<std::mutex> lock(w.mutex);
             if (have_tau) w.world->set_torque(as_vector(ta));
             for (long i = 0; i < n; ++i) w.world->step();
           },
           py::arg("n") = 1, py::arg("tau") = py::none(),
           "Advances n steps of dt (without the GIL); tau (nv,), when given, is set first and stays applied. Raises "
           "klimt.DivergenceError naming the step, time and body when the run diverges.")
      .def_property_readonly("q", [](const PyWorld& w) { return w.world->q(); }, "Independent coordinates (nq,), a copy.")
      .def_property_readonly("v", [](const PyWorld& w) { return w.world->v(); }, "Independent velocities (nv,), a copy.")
      .def_property_readonly("q_all",
                             [](py::object self) {
                               const PyWorld& w = self.cast<const PyWorld&>();
                               const Eigen::VectorXd& q = w.world->q_all();
                               return readonly_view(q.data(), {q.size()}, self);
                             },
                             "Every coordinate (nq_all,): a read-only view into the World, no copy; it changes as "
                             "the world steps.")
      .def_property_readonly("t", [](const PyWorld& w) { return w.world->time(); }, "Simulated time, s.")
      .def_property_readonly("steps", [](const PyWorld& w) { return w.world->steps(); })
      .def_property_readonly("energy", [](const PyWorld& w) { return w.world->energy(); },
                             "Kinetic plus potential energy (J) of the robot and the objects.")
      .def_property_readonly("coupling_residual", [](const PyWorld& w) { return w.world->coupling_residual(); })
      .def_property_readonly("closure_residual", [](const PyWorld& w) { return w.world->closure_residual(); })
      .def("body_pose",
           [](const PyWorld& w, const std::string& link) {
             return pose_array(w.world->body_pose(require_body(*w.model, link)));
           },
           py::arg("link"), "World pose (4x4 copy) of a link as Bullet has it.")
      .def("add_object",
           [](PyWorld& w, const std::string& name, const std::string& shape, const py::object& size, double radius,
              double length, double mass, const py::object& pose, const py::object& xyz, double friction,
              double restitution) {
             sim::ObjectSpec o;
             o.name = name;
             if (shape == "box") {
               o.geometry.kind = Geometry::Kind::Box;
               o.geometry.size = as_vector(vector_arg(size, 3, "World.add_object", "size", "a box's x, y, z extents"));
             } else if (shape == "sphere") {
               o.geometry.kind = Geometry::Kind::Sphere;
             } else if (shape == "cylinder") {
               o.geometry.kind = Geometry::Kind::Cylinder;
             } else if (shape == "capsule") {
               o.geometry.kind = Geometry::Kind::Capsule;
             } else {
               throw py::value_error("World.add_object: shape is '" + shape +
                                     "', expected 'box', 'sphere', 'cylinder' or 'capsule'");
             }
             o.geometry.radius = radius;
             o.geometry.length = length;
             o.mass = mass;
             o.friction = friction;
             o.restitution = restitution;
             if (!pose.is_none()) o.pose = pose_arg(pose, "World.add_object", "pose");
             if (!xyz.is_none()) o.pose.translation() = as_vector(vector_arg(xyz, 3, "World.add_object", "xyz"));
             std::lock_guard<std::mutex> lock(w.mutex);
             return w.world->add_object(o);
           },
           py::arg("name"), py::arg("shape") = "box", py::kw_only(), py::arg("size") = py::none(),
           py::arg("radius") = 0.0, py::arg("length") = 0.0, py::arg("mass") = 0.1, py::arg("pose") = py::none(),
           py::arg("xyz") = py::none(), py::arg("friction") = 0.8, py::arg("restitution") = 0.0,
           "Adds a free object: shape 'box' (size (3,)), 'sphere' (radius), 'cylinder' or 'capsule' (radius, length "
           "along z); mass 0 makes it static. Placed by pose (4x4) and/or xyz (3,). Returns its index.")
      .def_property_readonly("object_names",
                             [](const PyWorld& w) {
                               std::vector<std::string> n;
                               for (int i = 0; i < w.world->object_count(); ++i) n.push_back(w.world->object(i).name);
                               return n;
                             })
      .def("object_pose", [](const PyWorld& w, const py::object& o) { return pose_array(w.world->object_pose(object_arg(*w.world, o))); },
           py::arg("object"), "World pose (4x4 copy) of an object, by index or name.")
      .def("object_velocity",
           [](const PyWorld& w, const py::object& o) { return w.world->object_velocity(object_arg(*w.world, o)); },
           py::arg("object"), "Linear velocity (3,) of an object, m/s.")
      .def("attach",
           [](PyWorld& w, const py::object& o, const std::string& frame) {
             std::lock_guard<std::mutex> lock(w.mutex);
             w.world->attach(object_arg(*w.world, o), require_frame(*w.model, frame));
           },
           py::arg("object"), py::arg("frame"), "Holds the object rigidly at `frame` (a suction tool) until detach().")
      .def("detach",
           [](PyWorld& w, const py::object& o) {
             std::lock_guard<std::mutex> lock(w.mutex);
             w.world->detach(object_arg(*w.world, o));
           },
           py::arg("object"))
      .def("contacts", [](const PyWorld& w) { return contacts_list(w.world->contacts()); },
           "Contacts of the last step: list of dicts body_a, body_b ('link NAME', 'object NAME', 'ground'), point, "
           "normal (3,) and normal_force (N).")
      .def("stats",
           [](const PyWorld& w) {
             const sim::World::Stats s = w.world->stats();
             py::dict d;
             d["links"] = s.links;
             d["colliders"] = s.colliders;
             d["gear_constraints"] = s.gear_constraints;
             d["coupling_constraints"] = s.coupling_constraints;
             d["closure_constraints"] = s.closure_constraints;
             d["limit_constraints"] = s.limit_constraints;
             return d;
           })
      .def("__repr__", [](const PyWorld& w) {
        return "<klimt.World '" + w.model->name + "' t=" + format_number(w.world->time()) + " s>";
      });

}

void bind_simulation(py::module_& m) {
  py::class_<PySimulation>(m, "Simulation",
                           "Simulation(world, controller='computed-torque', *, record_rate=100, omega=60, zeta=1, "
                           "kp=None, kd=None, record_contacts=True)\n\nSteps a World along a reference with a "
                           "controller ('computed-torque', 'pd', 'passive') and records. Keeps the World alive.")
      .def(py::init([](const std::shared_ptr<PyWorld>& w, const std::string& controller, double record_rate, double omega,
                       double zeta, const py::object& kp, const py::object& kd, bool record_contacts) {
             sim::SimulationOptions o;
             o.record_rate = record_rate;
             o.record_contacts = record_contacts;
             o.controller.kind = sim::parse_controller(controller);
             o.controller.omega = omega;
             o.controller.zeta = zeta;
             const Model& mo = *w->model;
             if (!kp.is_none()) o.controller.kp = as_vector(vector_arg(kp, mo.nv, "Simulation", "kp", model_has(mo, "nv", mo.nv)));
             if (!kd.is_none()) o.controller.kd = as_vector(vector_arg(kd, mo.nv, "Simulation", "kd", model_has(mo, "nv", mo.nv)));
             auto s = new PySimulation;
             s->world = w;
             std::lock_guard<std::mutex> lock(w->mutex);
             s->simulation = std::make_unique<sim::Simulation>(*w->world, o);
             return s;
           }),
           py::arg("world"), py::arg("controller") = "computed-torque", py::kw_only(), py::arg("record_rate") = 100.0,
           py::arg("omega") = 60.0, py::arg("zeta") = 1.0, py::arg("kp") = py::none(), py::arg("kd") = py::none(),
           py::arg("record_contacts") = true)
      .def_property_readonly("world", [](const PySimulation& s) { return s.world; })
      .def("follow",
           [](PySimulation& s, const std::shared_ptr<PyTrajectory>& t) {
             if (t && t->model != s.world->model && t->model->nq != s.world->model->nq)
               throw py::value_error("Simulation.follow: the trajectory has nq = " + std::to_string(t->model->nq) +
                                     ", the world's model '" + s.world->model->name + "' has nq = " +
                                     std::to_string(s.world->model->nq));
             std::lock_guard<std::mutex> lock(s.world->mutex);
             s.simulation->follow(t ? &t->trajectory : static_cast<const Trajectory*>(nullptr));
             s.trajectory = t;
           },
           py::arg("trajectory"),
           "Follows a planned Trajectory (held at its end once over; kept alive), or None: hold the present pose.")
      .def("step",
           [](PySimulation& s, long n) {
             if (n < 0) throw py::value_error("Simulation.step: n is " + std::to_string(n) + ", expected n >= 0");
             py::gil_scoped_release release;
             std::lock_guard<std::mutex> lock(s.world->mutex);
             std::unique_lock<std::mutex> tl;
             if (s.trajectory) tl = std::unique_lock<std::mutex>(s.trajectory->mutex);
             for (long i = 0; i < n; ++i) s.simulation->step();
           },
           py::arg("n") = 1, "n control steps and world steps (without the GIL).")
      .def("run_until",
           [](PySimulation& s, double t) {
             py::gil_scoped_release release;
             std::lock_guard<std::mutex> lock(s.world->mutex);
             std::unique_lock<std::mutex> tl;
             if (s.trajectory) tl = std::unique_lock<std::mutex>(s.trajectory->mutex);
             s.simulation->run_until(t);
           },
           py::arg("t"), "Steps until `t` seconds of simulated time have passed since construction (without the GIL).")
      .def_property_readonly("q_ref", [](const PySimulation& s) { return Eigen::VectorXd(s.simulation->q_ref()); })
      .def("recording",
           [](const PySimulation& s) {
             const sim::Recording& r = s.simulation->recording();
             const auto nj = static_cast<py::ssize_t>(r.joints.size());
             py::dict d;
             d["joints"] = r.joints;
             d["t"] = owning_array(std::vector<double>(r.t), {static_cast<py::ssize_t>(r.t.size())});
             d["q"] = rows(r.q, nj);
             d["qd"] = rows(r.qd, nj);
             d["tau"] = rows(r.tau, nj);
             d["qref"] = rows(r.qref, nj);
             d["energy"] = owning_array(std::vector<double>(r.energy), {static_cast<py::ssize_t>(r.energy.size())});
             d["coupling_residual"] = owning_array(std::vector<double>(r.coupling_residual),
                                                   {static_cast<py::ssize_t>(r.coupling_residual.size())});
             return d;
           },
           "The recording so far as new arrays: dict of joints (names: every movable joint, dependent ones included), "
           "t (N,), q, qd, tau, qref (N, joints), energy, coupling_residual (N,).")
      .def("recording_csv", [](const PySimulation& s) { return s.simulation->recording().csv(); },
           "The recording as CSV text (as `klimt simulate --csv` writes it).")
      .def("summary",
           [](const PySimulation& s) {
             const sim::Summary x = s.simulation->summary();
             py::dict d;
             d["duration"] = x.duration;
             d["steps"] = x.steps;
             d["wall_time"] = x.wall_time;
             d["joints"] = x.joints;
             d["max_tracking_error"] = x.max_tracking_error;
             d["max_torque"] = x.max_torque;
             d["rms_torque"] = x.rms_torque;
             d["saturations"] = x.saturations;
             d["max_coupling_residual"] = x.max_coupling_residual;
             d["max_closure_residual"] = x.max_closure_residual;
             d["contact_samples"] = x.contact_samples;
             d["energy_start"] = x.energy_start;
             d["energy_end"] = x.energy_end;
             d["max_energy_drift"] = x.max_energy_drift;
             return d;
           },
           "Figures of the run so far (as `klimt simulate --json`).");
}

}  // namespace

void bind_sim(py::module_& m) {
  bind_world(m);
  bind_simulation(m);
}

}  // namespace klimt::python
