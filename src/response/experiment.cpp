// The experiment: the options checked, the loop linearised, the Bullet simulation of the loop
// under its excitation (sim::World and sim::Simulation: the reference is a function of time, a
// force an external joint force), and the measurements of the record.
#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/LU>

#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "response/internal.hpp"

namespace klimt::response {
namespace {

using Kind = Excitation::Kind;
using detail::Target;

// The excitation, input-shaped: s_shaped(t) = sum a_i s(t - t_i), s = 0 before it starts.
struct Shaped {
  const Signal& s;
  std::vector<Impulse> impulses;
  double value(double t) const {
    double v = 0;
    for (const Impulse& i : impulses)
      if (t - i.t >= -1e-12) v += i.amplitude * s.value(t - i.t);
    return v;
  }
  double rate(double t) const {
    double v = 0;
    for (const Impulse& i : impulses)
      if (t - i.t >= 0) v += i.amplitude * s.rate(t - i.t);
    return v;
  }
  double acceleration(double t) const {
    double v = 0;
    for (const Impulse& i : impulses)
      if (t - i.t >= 0) v += i.amplitude * s.acceleration(t - i.t);
    return v;
  }
  double stop_time() const { return s.stop_time() + impulses.back().t; }
};

// The lowest frequency an excitation asks for, and how many of its periods the duration needs.
void check_timing(const Options& o) {
  const Excitation& e = o.excitation;
  const double nyquist = 0.5 / o.dt;
  const std::string what = "--excite '" + to_string(e) + "'";
  if (!(o.duration > 0) || !std::isfinite(o.duration) || o.duration > 3600)
    throw Error("--duration: expected a positive number of seconds up to 3600, got " + format_number(o.duration));
  if (!(o.dt > 0) || o.dt > 0.01) throw Error("--dt: expected a step in (0, 0.01] s, got " + format_number(o.dt));
  const double top = e.kind == Kind::Sine ? e.f0 : e.f1;
  if ((e.kind == Kind::Sine || e.kind == Kind::Chirp || e.kind == Kind::Multisine) && top >= nyquist)
    throw Error(what + ": " + format_number(top) + " Hz is at or above the Nyquist frequency " + format_number(nyquist) +
                " Hz of the step dt = " + format_number(o.dt) + " s");
  const double periods = e.kind == Kind::Sine ? 10 : 8;
  if ((e.kind == Kind::Sine || e.kind == Kind::Chirp || e.kind == Kind::Multisine) && o.duration * e.f0 < periods)
    throw Error("--duration " + format_number(o.duration) + " s is too short for " + format_number(e.f0) + " Hz: " +
                to_string(e.kind) + " needs " + format_number(periods) + " periods of its lowest frequency (" +
                format_number(periods / e.f0) + " s)");
  if ((e.kind == Kind::Step || e.kind == Kind::Impulse) && !(e.start + 10 * o.dt < o.duration))
    throw Error("--duration " + format_number(o.duration) + " s: the step comes at " + format_number(e.start) +
                " s; the duration must leave time for the response");
  if (e.kind == Kind::Prbs && o.duration < 5)
    throw Error("--duration " + format_number(o.duration) + " s is too short for prbs: the estimate needs at least 5 s");
  if (!(o.settle < 0 || (o.settle <= 3600 && std::isfinite(o.settle))))
    throw Error("--settle: expected seconds up to 3600, got " + format_number(o.settle));
}

// The largest number not above n whose only prime factors are 2, 3 and 5 (fast transforms).
int fft_size_at_most(int n) {
  int best = 1;
  for (long a = 1; a <= n; a *= 2)
    for (long b = a; b <= n; b *= 3)
      for (long c = b; c <= n; c *= 5) best = std::max(best, static_cast<int>(c));
  return best;
}

struct Record {
  std::vector<double> t, u, y;
  std::vector<Eigen::Vector3d> tcp;
  std::vector<sim::Recording::Saturation> saturations;
  double wall = 0;
  long steps = 0;
};

// The record of a run relative to the operating point: the excitation, the output (a joint, its
// motor, or the TCP along the direction) and the TCP's displacement at every step.
Record measure(const Model& m, const LinearModel& L, const Options& o, const Target& target, const Shaped& s,
               const sim::Recording& r) {
  const int nv = m.nv;
  Record out;
  Data d(m);
  fk(m, d, L.q0);
  const Eigen::Isometry3d X0 = frame_pose(d, target.frame);
  Eigen::VectorXd q(nv);
  for (size_t k = 0; k < r.t.size(); ++k) {
    for (int iv = 0; iv < nv; ++iv) q[iv] = r.q[k][m.independent[iv]];
    fk(m, d, q);
    const Eigen::Isometry3d& X = frame_pose(d, target.frame);
    const Eigen::Vector3d dp = X.translation() - X0.translation();
    double y = 0;
    if (target.tcp) {
      if (target.row < 3) {
        y = dp[target.row];
      } else {
        const Eigen::AngleAxisd rot(X.linear() * X0.linear().transpose());
        y = (rot.angle() * rot.axis())[target.row - 3];
      }
    } else if (o.measure_motor) {
      const int motor = m.joints[target.joint].motor;
      y = r.q_motor[k][motor] - L.x0[nv + motor];
    } else {
      y = r.q[k][target.joint] - L.q0[target.iv];
    }
    out.t.push_back(r.t[k]);
    out.u.push_back(s.value(r.t[k]));
    out.y.push_back(y);
    out.tcp.push_back(dp);
  }
  return out;
}

// One simulated run of the loop under the (shaped) excitation.
Record simulate(const Model& m, const LinearModel& L, const Options& o, const Target& target, const Shaped& s) {
  const auto wall0 = std::chrono::steady_clock::now();
  const int nv = m.nv, nm = static_cast<int>(m.motors.size());
  sim::WorldOptions wo;
  wo.dt = o.dt;
  wo.gravity = o.gravity ? kGravity : Eigen::Vector3d::Zero();
  wo.ground = false;
  wo.joint_damping = o.joint_damping;
  wo.integrator = sim::Integrator::Euler;
  sim::World world(m, wo);
  world.set_state(L.q0, Eigen::VectorXd::Zero(nv));
  if (nm > 0) world.set_motor_state(L.x0.tail(nm), Eigen::VectorXd::Zero(nm));
  sim::SimulationOptions so;
  so.record_rate = 0;
  so.record_contacts = false;
  so.controller = detail::controller_options(m, o, L.q0);
  sim::Simulation sim(world, so);

  // The reference moves along dr; a force goes on the joint's actuator or on the links as J' d.
  const bool force = o.input != Input::Reference;
  const Eigen::VectorXd dr = L.dr;
  const Eigen::VectorXd r0 = L.r0;
  const bool smooth = L.derivatives;
  const sim::Simulation::ReferenceFunction reference = [&](double t, Eigen::Ref<Eigen::VectorXd> q,
                                                            Eigen::Ref<Eigen::VectorXd> v, Eigen::Ref<Eigen::VectorXd> a) {
    if (force) {
      q = r0;
      v.setZero();
      a.setZero();
      return;
    }
    q = r0 + s.value(t) * dr;
    if (smooth) {
      v = s.rate(t) * dr;
      a = s.acceleration(t) * dr;
    } else {
      v.setZero();
      a.setZero();
    }
  };
  Data fd(m);
  Eigen::Matrix<double, 6, Eigen::Dynamic> Jf(6, nv);
  const sim::Simulation::ExternalForce external = [&](double t, const Eigen::VectorXd& q, const Eigen::VectorXd&,
                                                       Eigen::Ref<Eigen::VectorXd> actuator, Eigen::Ref<Eigen::VectorXd> link) {
    const double f = s.value(t);
    if (target.iv >= 0) {
      actuator[target.iv] = f;
    } else {
      fk(m, fd, q);
      jacobian(m, fd, target.frame, Expressed::World, Jf);
      link = f * Jf.row(target.row).transpose();
    }
  };
  sim.follow(&reference);
  if (force) sim.set_external_force(&external);
  double settle = o.settle;
  if (settle < 0) settle = o.excitation.kind == Kind::Step || o.excitation.kind == Kind::Impulse ? 0.0 : 1.0;
  sim.run_until(std::max(o.duration, s.stop_time()) + settle);

  Record out = measure(m, L, o, target, s, sim.recording());
  out.saturations = sim.recording().saturations;
  out.steps = world.steps();
  out.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

// The frequency response the excitation allows, and its band.
void estimate(Result& res, const Signal& signal) {
  const Options& o = res.options;
  const Excitation& e = o.excitation;
  const double fs = 1 / o.dt;
  const int n_exc = static_cast<int>(std::min<size_t>(std::lround(o.duration / o.dt) + 1, res.t.size()));
  const std::vector<double> u(res.u.begin(), res.u.begin() + n_exc), y(res.y.begin(), res.y.begin() + n_exc);
  res.f_hi = fs / 3;
  switch (e.kind) {
    case Kind::Sine: {
      // The second half: the transient is gone.
      res.f_lo = res.f_hi = e.f0;
      res.frequency = sine_dwell(u, y, fs, e.f0, n_exc / 2);
      break;
    }
    case Kind::Chirp:
    case Kind::Prbs: {
      // The whole record: the response to the sweep's last frequencies comes after it ends.
      const int nseg = fft_size_at_most(n_exc / 4);
      res.f_lo = std::max({0.2, 2 * fs / nseg, e.kind == Kind::Chirp ? e.f0 : 0.0});
      if (e.kind == Kind::Chirp) res.f_hi = std::min(res.f_hi, e.f1);
      res.frequency = h1_welch(res.u, res.y, fs, nseg, res.f_lo, res.f_hi);
      break;
    }
    case Kind::Multisine: {
      const int period = static_cast<int>(std::lround(signal.period() / o.dt));
      const int skip = std::max(period, (n_exc / 5 + period - 1) / period * period);
      std::vector<double> lines;
      for (double f : signal.lines())
        if (f <= res.f_hi) lines.push_back(f);
      res.f_lo = lines.empty() ? e.f0 : lines.front();
      res.f_hi = lines.empty() ? e.f1 : lines.back();
      res.frequency = periodic_average(u, y, fs, period, skip, lines);
      break;
    }
    case Kind::Step:
    case Kind::Impulse: {
      const double T = res.t.back() - res.t.front();
      res.f_lo = std::max(0.2, 2 / T);
      res.frequency = step_derivative(res.u, res.y, fs, res.f_lo, res.f_hi);
      break;
    }
  }
  res.resonances = find_peaks(res.frequency->points, false);
  res.dips = find_peaks(res.frequency->points, true);
  // Below the static gain of the loop (the linearisation's at 0 Hz) where it has one.
  std::optional<double> static_db;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(res.linear.K);
  if (lu.isInvertible()) {
    const double gain = std::abs(res.linear.c.dot(lu.solve(res.linear.b0)));
    if (gain > 0) static_db = 20 * std::log10(gain);
  }
  res.bandwidth_hz = bandwidth(res.frequency->points, static_db);
  // Against the linearisation, where the estimate is coherent.
  Result::Deviation dc, dd;
  for (const FrequencyPoint& p : res.frequency->points) {
    if (p.coherence && *p.coherence < 0.9) continue;
    for (auto [dev, discrete] : {std::pair{&dc, false}, std::pair{&dd, true}}) {
      const std::complex<double> H = frequency_response(res.linear, p.f_hz, discrete);
      double dphase = p.phase_deg - std::arg(H) * 180 / M_PI;
      dphase -= 360 * std::round(dphase / 360);
      dev->max_db = std::max(dev->max_db, std::abs(p.magnitude_db - 20 * std::log10(std::abs(H))));
      dev->max_deg = std::max(dev->max_deg, std::abs(dphase));
      ++dev->points;
    }
  }
  res.vs_continuous = dc;
  res.vs_discrete = dd;
}

}  // namespace

void make_elastic(Model& model, const std::string& joint, const Elastic& e) {
  const int iv = require_coordinate(model, joint, "--elastic");
  JointInfo& j = model.joints[model.independent[iv]];
  const std::string what = "--elastic " + joint + ": ";
  if (!(e.stiffness > 0) || !std::isfinite(e.stiffness))
    throw Error(what + "stiffness " + format_number(e.stiffness) + " (must be positive)");
  if (!(e.motor_inertia > 0) || !std::isfinite(e.motor_inertia))
    throw Error(what + "motor inertia " + format_number(e.motor_inertia) + " (must be positive)");
  if (!(e.damping >= 0) || !std::isfinite(e.damping)) throw Error(what + "damping " + format_number(e.damping) + " (must not be negative)");
  j.elastic = e;
  // Motor coordinates in joint order, as compile() numbers them.
  model.motors.clear();
  for (int k = 0; k < static_cast<int>(model.joints.size()); ++k) {
    model.joints[k].motor = model.joints[k].elastic ? static_cast<int>(model.motors.size()) : -1;
    if (model.joints[k].elastic) model.motors.push_back(k);
  }
}

Model with_payload(const Model& model, const Options& options) {
  Model m = model;
  if (options.payload == 0) return m;
  if (!std::isfinite(options.payload) || options.payload < 0)
    throw Error("--payload: expected a mass of at least 0 kg, got " + format_number(options.payload));
  std::string frame = options.payload_frame.empty() ? options.tcp : options.payload_frame;
  if (frame.empty()) {
    for (const FrameInfo& f : m.frames)
      if (f.body >= 0) {
        frame = f.name;
        break;
      }
    if (frame.empty()) frame = m.bodies.back().name;
  }
  require_frame(m, frame, "--payload");
  Payload p;
  p.mass = options.payload;
  add_payload(m, frame, p);
  return m;
}

// The modes need no excitation: without one, the first joint's actuator and position stand for it.
static Options with_target(const Model& model, Options options) {
  if (options.joint.empty() && options.tcp.empty() && model.nv > 0) options.joint = model.joints[model.independent[0]].name;
  return options;
}

Result analyse(const Model& model, const Options& given) {
  const Options options = with_target(model, given);
  Result res;
  res.model_name = model.name;
  res.source = options.source.empty() ? model.source : options.source;
  res.options = options;
  res.controller = sim::to_string(options.controller);
  const Model m = with_payload(model, options);
  res.linear = linearise(m, options);
  res.modes = modes(res.linear);
  res.antiresonances_hz = antiresonances(res.linear);
  res.tcp_frame = detail::resolve_target(m, options).frame_name;
  return res;
}

Result run(const Model& model, const Options& options) {
  check_timing(options);
  detail::resolve_target(model, options);
  Result res = analyse(model, options);
  const Model m = with_payload(model, options);
  const Target target = detail::resolve_target(m, options);
  const Signal signal(options.excitation, options.dt, options.duration);

  std::vector<Impulse> shaper{{0, 1}};
  if (options.shaper != Shaper::None) {
    // Against the chosen mode: the one nearest the frequency given, else the one this input
    // drives and this output sees most.
    const Mode* mode = nullptr;
    for (const Mode& md : res.modes)
      if (md.f_hz > 0 && !md.unstable && md.damping_ratio && *md.damping_ratio < 1 &&
          (!mode || (options.shape_f_hz ? std::abs(md.f_hz - *options.shape_f_hz) < std::abs(mode->f_hz - *options.shape_f_hz)
                                        : std::abs(md.participation) > std::abs(mode->participation))))
        mode = &md;
    if (!mode && !options.shape_f_hz) throw Error("--shape: the loop has no mode that rings to shape against");
    res.shaper_f_hz = options.shape_f_hz ? *options.shape_f_hz : mode->f_hz;
    res.shaper_zeta = options.shape_zeta ? *options.shape_zeta : (mode ? std::min(0.99, std::max(0.0, *mode->damping_ratio)) : 0.0);
    shaper = shaper_impulses(options.shaper, res.shaper_f_hz, res.shaper_zeta);
    res.shaper = shaper;
    const Record plain = simulate(m, res.linear, options, target, Shaped{signal, {{0, 1}}});
    res.y_unshaped = plain.y;
    res.residual_unshaped = residual_vibration(plain.t, plain.tcp, signal.stop_time());
    res.residual_output_unshaped = residual_vibration(plain.t, plain.y, signal.stop_time());
    res.wall_time += plain.wall;
  }
  const Shaped shaped{signal, shaper};
  Record rec = simulate(m, res.linear, options, target, shaped);
  res.t = std::move(rec.t);
  res.u = std::move(rec.u);
  res.y = std::move(rec.y);
  res.tcp = std::move(rec.tcp);
  res.wall_time += rec.wall;
  res.steps = rec.steps;
  res.saturations = rec.saturations;
  if (!res.saturations.empty()) {
    const sim::Recording::Saturation& s = res.saturations.front();
    warn(detail::context(model, options) + "the actuator of joint '" + s.joint + "' saturated at its effort limit " +
         format_number(s.limit) + " at t = " + format_number(std::round(s.t * 1e6) / 1e6) + " s (" +
         std::to_string(res.saturations.size()) + " times in all): the response is not that of the linear loop; lower the amplitude");
  }
  res.simulated = res.t.empty() ? 0 : res.t.back();

  const Kind kind = options.excitation.kind;
  if (kind == Kind::Step) {
    const double target_value =
        options.input == Input::Reference ? options.excitation.amplitude * res.linear.commanded : std::nan("");
    res.step = step_metrics(res.t, res.y, options.excitation.start, res.t.back(), target_value);
  }
  // The residual vibration of the TCP and of the measured output after the stop (the shaped
  // excitation's).
  res.residual = residual_vibration(res.t, res.tcp, shaped.stop_time());
  res.residual_output = residual_vibration(res.t, res.y, shaped.stop_time());
  estimate(res, signal);
  return res;
}

std::vector<SweepPoint> sweep(const Model& model, const Options& options, const std::vector<Eigen::VectorXd>& poses,
                              const std::vector<double>& payloads) {
  std::vector<SweepPoint> out;
  const std::vector<Eigen::VectorXd> qs = poses.empty() ? std::vector<Eigen::VectorXd>{options.q0} : poses;
  const std::vector<double> ms = payloads.empty() ? std::vector<double>{options.payload} : payloads;
  for (const Eigen::VectorXd& q : qs)
    for (double mass : ms) {
      Options o = with_target(model, options);
      o.q0 = q;
      o.payload = mass;
      const Model m = with_payload(model, o);
      SweepPoint p;
      p.q0 = detail::operating_point(m, o);
      p.payload = mass;
      p.modes = modes(linearise(m, o));
      out.push_back(std::move(p));
    }
  return out;
}

}  // namespace klimt::response
