// sim::Simulation: steps a World along a reference with a controller and records the run;
// joint input files; the CSV of a recording.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "klimt/sim.hpp"
#include "sim/recording_csv.hpp"
#include "model/checks.hpp"

namespace klimt::sim {

namespace {

// The input at time t, linearly interpolated (held before the first and after the last row);
// `rate` gets the slope of the segment (zero outside). No allocation.
void interpolate(const JointInput& input, double t, Eigen::VectorXd& value, Eigen::VectorXd* rate) {
  const std::vector<double>& ts = input.t;
  const size_t k = std::upper_bound(ts.begin(), ts.end(), t) - ts.begin();
  if (rate) rate->setZero();
  if (k == 0 || t <= ts.front()) {
    value = input.values.front();
  } else if (k >= ts.size()) {
    value = input.values.back();
  } else {
    const double dt = ts[k] - ts[k - 1], u = (t - ts[k - 1]) / dt;
    value = (1 - u) * input.values[k - 1] + u * input.values[k];
    if (rate) *rate = (input.values[k] - input.values[k - 1]) / dt;
  }
}

// The bodies under body `root` (itself included): a free robot and what is mounted on it.
std::vector<int> bodies_under(const Model& m, int root) {
  std::vector<int> out;
  for (int b = 0; b < static_cast<int>(m.bodies.size()); ++b) {
    int a = b;
    while (a >= 0 && a != root) a = m.bodies[a].parent;
    if (a == root) out.push_back(b);
  }
  return out;
}

}  // namespace

struct Simulation::Impl {
  Impl(World& w, const SimulationOptions& o)
      : world(w), options(o), model(w.model()), controller(w.model(), with_gravity(o.controller, w)),
        ref_data(w.model()) {}

  static ControllerOptions with_gravity(ControllerOptions c, const World& w) {
    c.gravity = w.options().gravity;
    return c;
  }

  World& world;
  SimulationOptions options;
  const Model& model;
  Controller controller;
  Data ref_data;  // the reference expanded to every joint
  const Trajectory* trajectory = nullptr;
  const JointInput* input = nullptr;
  const ReferenceFunction* function = nullptr;
  const ExternalForce* external = nullptr;
  // q, v: the link state; q_meas, v_meas: what the controller measures (an elastic joint's motor).
  Eigen::VectorXd q, v, q_meas, v_meas, q_hold, q_ref, v_ref, a_ref, tau, tau_all, tau_ext, tau_link;
  Eigen::VectorXi saturated, was_saturated;
  Recording recording;
  // Per joint (all movable joints, model.joints order), over every step.
  std::vector<double> max_error, max_tau, sum_tau2;
  // The joints recorded and summarised (all but the floating roots), and per independent velocity
  // its joint.
  std::vector<int> recorded, joint_of_v;
  // Per floating root (Recording::bases order): the bodies under it, for its momentum.
  std::vector<std::vector<int>> base_bodies;
  void add_base(int joint);
  // A trajectory's samples have a rate per coordinate (nq); a floating robot has nq != nv: they
  // are sampled here and the one-coordinate joints' rates taken over (the root's are zero).
  Eigen::VectorXd v_coords, a_coords;
  void sample(const Trajectory& tr, double t);
  long steps = 0;
  double next_record = 0;
  double max_coupling = 0, max_closure = 0, energy_start = 0, max_drift = 0;
  long contact_samples = 0;
  double wall = 0;

  void reference(double t);
  void record();
};

Simulation::Simulation(World& world, const SimulationOptions& options)
    : impl_(std::make_unique<Impl>(world, options)) {
  Impl& s = *impl_;
  const Model& m = s.model;
  if (!(options.record_rate >= 0) || !std::isfinite(options.record_rate))
    throw Error("simulation: record rate must not be negative, got " + format_number(options.record_rate));
  s.q = world.q();
  s.v = world.v();
  s.q_meas = s.q;
  s.v_meas = s.v;
  s.tau_ext = Eigen::VectorXd::Zero(m.nv);
  s.tau_link = Eigen::VectorXd::Zero(m.nv);
  for (int k : m.motors) s.recording.motors.push_back(m.joints[k].name);
  s.q_hold = s.q;
  s.q_ref = s.q_hold;
  s.v_ref = Eigen::VectorXd::Zero(m.nv);
  s.a_ref = Eigen::VectorXd::Zero(m.nv);
  s.v_coords = Eigen::VectorXd::Zero(m.nq);
  s.a_coords = Eigen::VectorXd::Zero(m.nq);
  s.tau = Eigen::VectorXd::Zero(m.nv);
  s.tau_all = Eigen::VectorXd::Zero(m.nv_all);
  s.saturated = Eigen::VectorXi::Zero(m.nv);
  s.was_saturated = Eigen::VectorXi::Zero(m.nv);
  for (size_t i = 0; i < m.joints.size(); ++i) {
    s.recording.joints.push_back(m.joints[i].name);
    if (m.joints[i].type == JointType::Floating) s.add_base(static_cast<int>(i));
    else s.recorded.push_back(static_cast<int>(i));
  }
  // One free robot keeps the plain base.x columns; several are told apart by their joints' names.
  if (s.recording.bases.size() > 1)
    for (Recording::Base& b : s.recording.bases) b.label = m.joints[b.joint].name;
  s.joint_of_v.assign(m.nv, -1);
  for (int ji : m.independent)
    for (int c = 0; c < m.joints[ji].nv; ++c) s.joint_of_v[m.joints[ji].iv + c] = ji;
  const size_t n = m.joints.size();
  s.max_error.assign(n, 0);
  s.max_tau.assign(n, 0);
  s.sum_tau2.assign(n, 0);
  s.energy_start = world.energy();
  s.record();
}

Simulation::~Simulation() = default;

void Simulation::follow(const Trajectory* trajectory) {
  if (trajectory)
    detail::check_size("Simulation::follow", "the trajectory", trajectory->start().size(), impl_->model,
                       detail::Dim::nq, "coordinates");
  impl_->trajectory = trajectory;
  impl_->input = nullptr;
  impl_->function = nullptr;
  impl_->reference(impl_->world.time());
}
void Simulation::follow(const JointInput* input) {
  if (input) {
    const bool torque = input->kind == JointInput::Kind::Torque;
    if (input->values.size() != input->t.size())
      throw Error("Simulation::follow: the input has " + std::to_string(input->t.size()) + " times and " +
                  std::to_string(input->values.size()) + " rows of values");
    if (torque && input->t.empty()) throw Error("Simulation::follow: a torque input without rows");
    for (const Eigen::VectorXd& values : input->values)
      detail::check_size("Simulation::follow", torque ? "a row of torques" : "a row of positions", values.size(),
                         impl_->model, torque ? detail::Dim::nv : detail::Dim::nq);
  }
  impl_->input = input;
  impl_->trajectory = nullptr;
  impl_->function = nullptr;
  impl_->reference(impl_->world.time());
}

void Simulation::follow(const ReferenceFunction* reference) {
  impl_->function = reference;
  impl_->trajectory = nullptr;
  impl_->input = nullptr;
  impl_->reference(impl_->world.time());
}

void Simulation::set_external_force(const ExternalForce* force) {
  impl_->external = force;
  if (!force) impl_->world.set_link_torque(Eigen::VectorXd::Zero(impl_->model.nv));
}

void Simulation::Impl::reference(double t) {
  v_ref.setZero();
  a_ref.setZero();
  if (function) {
    (*function)(t, q_ref, v_ref, a_ref);
  } else if (trajectory) {
    if (t < trajectory->duration()) {
      sample(*trajectory, t);
    } else {
      sample(*trajectory, trajectory->duration());
      v_ref.setZero();
      a_ref.setZero();
    }
  } else if (input && input->kind == JointInput::Kind::Position && !input->t.empty()) {
    interpolate(*input, t, q_ref, &v_ref);
  } else {
    q_ref = q_hold;
  }
}

void Simulation::Impl::sample(const Trajectory& tr, double t) {
  if (model.nq == model.nv) {
    tr.sample(t, q_ref, v_ref, a_ref);
    return;
  }
  tr.sample(t, q_ref, v_coords, a_coords);
  for (int ji : model.independent) {
    const JointInfo& j = model.joints[ji];
    if (j.nq != 1) continue;
    v_ref[j.iv] = v_coords[j.iq];
    a_ref[j.iv] = a_coords[j.iq];
  }
}

void Simulation::step() {
  Impl& s = *impl_;
  const auto start = std::chrono::steady_clock::now();
  const Model& m = s.model;
  // The reference at the present time was taken at the end of the last step (or by follow()).
  const double t = s.world.time();
  const Eigen::VectorXd& q_all = s.world.q_all();
  const Eigen::VectorXd& v_all = s.world.v_all();
  // The independent state, read out of every coordinate.
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    s.q.segment(j.iq, j.nq) = q_all.segment(j.iq_all, j.nq);
    s.v.segment(j.iv, j.nv) = v_all.segment(j.iv_all, j.nv);
  }
  s.q_meas = s.q;
  s.v_meas = s.v;
  for (int k = 0; k < static_cast<int>(m.motors.size()); ++k) {
    const JointInfo& j = m.joints[m.motors[k]];
    s.q_meas[j.iq] = s.world.motor_q()[k];
    s.v_meas[j.iv] = s.world.motor_v()[k];
  }
  if (s.input && s.input->kind == JointInput::Kind::Torque) {
    interpolate(*s.input, t, s.tau, nullptr);
    s.saturated.setZero();
  } else {
    s.controller.compute(s.q_meas, s.v_meas, s.q_ref, s.v_ref, s.a_ref, s.tau, s.saturated);
  }
  if (s.external) {
    s.tau_ext.setZero();
    s.tau_link.setZero();
    (*s.external)(t, s.q, s.v, s.tau_ext, s.tau_link);
    s.tau += s.tau_ext;
    s.world.set_link_torque(s.tau_link);
  }
  // Saturation events: one per joint while it stays saturated.
  for (int k = 0; k < m.nv; ++k) {
    if (s.saturated[k] && !s.was_saturated[k]) {
      const JointInfo& j = m.joints[s.joint_of_v[k]];
      s.recording.saturations.push_back({t, j.name, s.tau[k], s.controller.effort()[k]});
    }
    s.was_saturated[k] = s.saturated[k];
  }
  s.world.set_torque(s.tau);
  s.world.step();
  ++s.steps;
  // The reference at the new time: what the state just reached is compared with.
  s.reference(s.world.time());

  // Tracking error against the reference of this step, every joint.
  expand_dependent(m, s.ref_data, s.q_ref);
  s.tau_all.setZero();
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    s.tau_all.segment(j.iv_all, j.nv) = s.tau.segment(j.iv, j.nv);
  }
  for (int i : s.recorded) {
    const JointInfo& j = m.joints[i];
    s.max_error[i] = std::max(s.max_error[i], std::abs(s.world.q_all()[j.iq_all] - s.ref_data.q_all[j.iq_all]));
    const double tj = s.tau_all[j.iv_all];
    s.max_tau[i] = std::max(s.max_tau[i], std::abs(tj));
    s.sum_tau2[i] += tj * tj;
  }
  if (s.options.record_rate == 0 || s.world.time() + 1e-12 >= s.next_record) s.record();
  s.wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Simulation::Impl::add_base(int joint) {
  Recording::Base b;
  b.joint = joint;
  recording.bases.push_back(b);
  base_bodies.push_back(bodies_under(model, model.joints[joint].body));
}

void Simulation::Impl::record() {
  const Model& m = model;
  const double t = world.time();
  Recording& r = recording;
  const size_t n = m.joints.size();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n), qd = q, tq = q, qr = q;
  expand_dependent(m, ref_data, q_ref);
  for (const int i : recorded) {
    const JointInfo& j = m.joints[i];
    q[i] = world.q_all()[j.iq_all];
    qd[i] = world.v_all()[j.iv_all];
    tq[i] = tau_all[j.iv_all];
    qr[i] = ref_data.q_all[j.iq_all];
  }
  r.t.push_back(t);
  r.q.push_back(q);
  r.qd.push_back(qd);
  r.tau.push_back(tq);
  r.qref.push_back(qr);
  if (!m.motors.empty()) r.q_motor.push_back(world.motor_q());
  for (size_t i = 0; i < r.bases.size(); ++i) {
    Recording::Base& b = r.bases[i];
    b.pose.push_back(world.q_all().segment<7>(m.joints[b.joint].iq_all));
    const World::Momentum mo = world.momentum(base_bodies[i]);
    b.com.push_back(mo.com);
    b.p.push_back(mo.p);
    b.L.push_back(mo.L);
  }
  const double e = world.energy();
  r.energy.push_back(e);
  if (std::abs(energy_start) > 0) max_drift = std::max(max_drift, std::abs(e - energy_start) / std::abs(energy_start));
  const double cr = world.coupling_residual(), lr = world.closure_residual();
  r.coupling_residual.push_back(cr);
  r.closure_residual.push_back(lr);
  max_coupling = std::max(max_coupling, cr);
  max_closure = std::max(max_closure, lr);
  if (options.record_contacts) {
    r.contacts.push_back(world.contacts());
    if (!world.contacts().empty()) ++contact_samples;
  }
  next_record = options.record_rate > 0 ? t + 1.0 / options.record_rate : t;
}

void Simulation::run_until(double time) {
  const double dt = impl_->world.options().dt;
  while (impl_->world.time() + 0.5 * dt < time) step();
}

World& Simulation::world() { return impl_->world; }
const Recording& Simulation::recording() const { return impl_->recording; }
const Eigen::VectorXd& Simulation::q_ref() const { return impl_->q_ref; }

Summary Simulation::summary() const {
  const Impl& s = *impl_;
  const Model& m = s.model;
  Summary out;
  out.duration = s.world.time();
  out.steps = s.steps;
  out.wall_time = s.wall;
  for (int i : s.recorded) {
    out.joints.push_back(m.joints[i].name);
    out.max_tracking_error.push_back(s.max_error[i]);
    out.max_torque.push_back(s.max_tau[i]);
    out.rms_torque.push_back(s.steps > 0 ? std::sqrt(s.sum_tau2[i] / s.steps) : 0.0);
    out.effort_limit.push_back(m.joints[i].effort);
  }
  out.saturations = static_cast<int>(s.recording.saturations.size());
  out.max_coupling_residual = s.max_coupling;
  out.max_closure_residual = s.max_closure;
  out.contact_samples = s.contact_samples;
  out.energy_start = s.energy_start;
  out.energy_end = s.recording.energy.empty() ? s.energy_start : s.recording.energy.back();
  out.max_energy_drift = s.max_drift;
  return out;
}

bool Recording::is_base(std::size_t i) const {
  for (const Base& b : bases)
    if (b.joint == static_cast<int>(i)) return true;
  return false;
}

std::string Recording::csv() const {
  std::ostringstream out;
  out.precision(10);
  out << "t";
  for (const char* prefix : {"q.", "qd.", "tau.", "qref."})
    for (size_t i = 0; i < joints.size(); ++i)
      if (!is_base(i)) out << ',' << prefix << joints[i];
  out << ",energy";
  for (const std::string& name : motors) out << ",qm." << name;
  base_columns_header(out, *this);
  out << '\n';
  for (size_t k = 0; k < t.size(); ++k) {
    out << t[k];
    for (const std::vector<Eigen::VectorXd>* column : {&q, &qd, &tau, &qref})
      for (Eigen::Index i = 0; i < (*column)[k].size(); ++i)
        if (!is_base(i)) out << ',' << (*column)[k][i];
    out << ',' << energy[k];
    if (!motors.empty())
      for (Eigen::Index i = 0; i < q_motor[k].size(); ++i) out << ',' << q_motor[k][i];
    base_columns_row(out, *this, k);
    out << '\n';
  }
  return out.str();
}

JointInput read_joint_input(const std::string& text, const std::string& source, const Model& model,
                            JointInput::Kind kind) {
  JointInput input;
  input.kind = kind;
  std::istringstream lines(text);
  std::string line;
  int line_no = 0;
  std::vector<int> columns;  // independent index per column after t
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream in(l);
    while (std::getline(in, cell, ',')) {
      const size_t a = cell.find_first_not_of(" \t\r"), b = cell.find_last_not_of(" \t\r");
      cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
    }
    return cells;
  };
  while (std::getline(lines, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    const std::vector<std::string> cells = split(line);
    const std::string where = source + ":" + std::to_string(line_no);
    if (columns.empty() && input.t.empty()) {
      if (cells.empty() || cells[0] != "t") throw Error(where + ": the header must start with 't'");
      for (size_t c = 1; c < cells.size(); ++c) {
        const int j = model.joint_index(cells[c]);
        if (j < 0 || model.joints[j].iv < 0)
          throw Error(where + ": column " + std::to_string(c + 1) + ": '" + cells[c] +
                      "' is not an independent joint of the model");
        columns.push_back(model.joints[j].iv);
      }
      if (columns.empty()) throw Error(where + ": the header names no joint");
      continue;
    }
    if (cells.size() != columns.size() + 1)
      throw Error(where + ": expected " + std::to_string(columns.size() + 1) + " values, got " +
                  std::to_string(cells.size()));
    Eigen::VectorXd values = kind == JointInput::Kind::Position ? model.q_initial : Eigen::VectorXd::Zero(model.nv);
    double t = 0;
    for (size_t c = 0; c < cells.size(); ++c) {
      size_t used = 0;
      double value = 0;
      try {
        value = std::stod(cells[c], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != cells[c].size() || !std::isfinite(value))
        throw Error(where + ": column " + std::to_string(c + 1) + ": '" + cells[c] + "' is not a finite number");
      if (c == 0) t = value;
      else values[columns[c - 1]] = value;
    }
    if (!input.t.empty() && !(t > input.t.back()))
      throw Error(where + ": times must increase, got " + format_number(t) + " after " + format_number(input.t.back()));
    input.t.push_back(t);
    input.values.push_back(values);
  }
  if (input.t.empty()) throw Error(source + ": no rows of input");
  return input;
}

}  // namespace klimt::sim
