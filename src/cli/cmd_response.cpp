// klimt response MODEL|SCENE (--joint NAME | --tcp FRAME --direction D) [--excite SPEC] [--modes]
//                [--controller pd|computed-torque] [--kp V|NAME=V,...] [--kd ...] [--omega W --zeta Z]
//                [--q0 POSE[;POSE...]] [--gravity on|off] [--payload KG[,KG...]] [--input reference|torque|force]
//                [--measure link|motor] [--duration S] [--settle S] [--dt S] [--shape zv|zvd] [-o DIR] [--json]
#include <cmath>
#include <iostream>
#include <limits>
#include <sstream>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/response.hpp"

namespace klimt::cli {
namespace {

struct ResponseArgs {
  Globals globals;
  std::string model, controller, kp, kd, q0, gravity, payload, payload_frame, joint, tcp, direction = "x",
                                                input = "reference", measure = "link", excite, shape, output_dir, elastic;
  // NaN: not given (the model's, scene's or library's default); any value given is checked.
  static constexpr double unset = std::numeric_limits<double>::quiet_NaN();
  double omega = unset, zeta = unset, duration = unset, settle = unset, dt = unset, joint_damping = unset,
         shape_freq = unset, shape_zeta = unset;
  bool modes = false, json = false;
};

// "V" (every joint) or "NAME=V,...".
std::vector<std::pair<std::string, double>> parse_gains(const std::string& text, const std::string& what) {
  std::vector<std::pair<std::string, double>> out;
  if (text.empty()) return out;
  if (text.find('=') == std::string::npos) return {{"", parse_finite(text, what)}};
  for (const std::string& item : split(text, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw Error(what + ": '" + item + "' is not NAME=VALUE (or give one value for every joint)");
    out.emplace_back(item.substr(0, eq), parse_finite(item.substr(eq + 1), what + " " + item.substr(0, eq)));
  }
  return out;
}

// A scene file names robots (a top-level `robots:`); a robot file has no such key.
bool is_scene(const std::string& path) {
  if (path.size() < 5 || (path.substr(path.size() - 5) != ".yaml" && path.substr(path.size() - 4) != ".yml")) return false;
  std::istringstream lines(read_text_file(path));
  std::string line;
  while (std::getline(lines, line))
    if (line.rfind("robots:", 0) == 0) return true;
  return false;
}

void print_summary(const response::Result& r, const std::vector<response::SweepPoint>& sweep,
                   const std::vector<std::string>& files, const std::string& dir) {
  std::printf("%s: %s loop, %zu modes\n", r.model_name.c_str(), r.controller.c_str(), r.modes.size());
  for (size_t i = 0; i < r.modes.size() && i < 8; ++i) {
    const response::Mode& m = r.modes[i];
    std::printf("  mode %zu: %8.3f Hz%s  damping %s\n", i + 1, m.f_hz, m.unstable ? " (unstable)" : "",
                m.damping_ratio ? std::to_string(*m.damping_ratio).c_str() : "-");
  }
  for (double f : r.antiresonances_hz) std::printf("  antiresonance %.3f Hz\n", f);
  if (r.step) {
    const response::StepMetrics& s = *r.step;
    auto v = [](const std::optional<double>& x) { return x ? std::to_string(*x) : std::string("-"); };
    std::printf("  step: rise %s s, peak %s s, overshoot %s %%, settling %s s, steady-state error %g\n",
                v(s.rise_time).c_str(), v(s.peak_time).c_str(), v(s.overshoot).c_str(), v(s.settling_time).c_str(),
                s.steady_state_error);
  }
  if (r.residual && r.residual->peak_amplitude > 0)
    std::printf("  residual vibration at '%s': %.3g m peak%s%s\n", r.tcp_frame.c_str(), r.residual->peak_amplitude,
                r.residual->dominant_frequency ? (", " + std::to_string(*r.residual->dominant_frequency) + " Hz").c_str() : "",
                r.residual->decay_time ? (", decay " + std::to_string(*r.residual->decay_time) + " s").c_str() : "");
  if (r.frequency) {
    std::printf("  frequency response (%s): %zu points, %.2f..%.2f Hz, bandwidth %s\n", r.frequency->method.c_str(),
                r.frequency->points.size(), r.f_lo, r.f_hi,
                r.bandwidth_hz ? (std::to_string(*r.bandwidth_hz) + " Hz").c_str() : "-");
    for (const response::Peak& p : r.resonances) std::printf("  resonance %.3f Hz (%.1f dB)\n", p.f_hz, p.magnitude_db);
    if (r.vs_discrete)
      std::printf("  simulated vs discrete linearisation: %.3g dB, %.3g deg at most\n", r.vs_discrete->max_db, r.vs_discrete->max_deg);
  }
  if (!r.t.empty())
    std::printf("  simulated %.2f s in %.2f s wall (%ld steps)\n", r.simulated, r.wall_time, r.steps);
  if (!sweep.empty()) std::printf("  sweep: %zu operating points\n", sweep.size());
  std::printf("  wrote %s:", dir.c_str());
  for (const std::string& f : files) std::printf(" %s", f.c_str());
  if (!r.saturations.empty()) std::printf("\n  %zu actuator saturations (see the warning)", r.saturations.size());
  std::printf("\n");
}

int run_response(const ResponseArgs& a) {
  response::Options o;
  Model model;
  std::vector<std::string> payloads;
  if (is_scene(a.model)) {
    LoadOptions load;
    load.package_path = a.globals.package_path;
    response::SceneSubject s = response::scene_subject(read_scene(a.model), load);
    model = std::move(s.model);
    o = s.options;
    payloads = s.payloads;
  } else {
    model = compile(load_chain(a.model, a.globals));
    o.source = a.model;
  }
  // Gearbox compliance added on the command line: NAME=STIFFNESS:DAMPING:MOTOR_INERTIA,...
  if (!a.elastic.empty())
    for (const std::string& item : split(a.elastic, ',')) {
      const auto eq = item.find('=');
      const std::vector<std::string> v = eq == std::string::npos ? std::vector<std::string>{} : split(item.substr(eq + 1), ':');
      if (v.size() != 3) throw Error("--elastic: '" + item + "' is not NAME=STIFFNESS:DAMPING:MOTOR_INERTIA");
      const std::string name = item.substr(0, eq);
      Elastic e;
      e.stiffness = parse_finite(v[0], "--elastic " + name + " stiffness");
      e.damping = parse_finite(v[1], "--elastic " + name + " damping");
      e.motor_inertia = parse_finite(v[2], "--elastic " + name + " motor inertia");
      response::make_elastic(model, name, e);
    }
  if (!a.controller.empty()) o.controller = sim::parse_controller(a.controller);
  if (o.controller == sim::ControllerKind::Passive) throw Error("--controller: the loop needs pd or computed-torque");
  auto given = [](double v) { return !std::isnan(v); };
  if (given(a.omega)) o.omega = a.omega;
  if (given(a.zeta)) o.zeta = a.zeta;
  if (!a.kp.empty()) o.kp = parse_gains(a.kp, "--kp");
  if (!a.kd.empty()) o.kd = parse_gains(a.kd, "--kd");
  if (!a.gravity.empty() && a.gravity != "on" && a.gravity != "off") throw Error("--gravity: expected on or off, got '" + a.gravity + "'");
  if (!a.gravity.empty()) o.gravity = a.gravity == "on";
  if (given(a.dt)) o.dt = a.dt;
  if (given(a.joint_damping)) {
    if (!(a.joint_damping >= 0) || !std::isfinite(a.joint_damping))
      throw Error("--joint-damping: " + format_number(a.joint_damping) + " (must be finite and not negative)");
    o.joint_damping = a.joint_damping;
  }
  o.joint = a.joint;
  o.tcp = a.tcp;
  o.direction = response::parse_direction(a.direction);
  o.input = response::parse_input(a.input);
  if (a.measure != "link" && a.measure != "motor") throw Error("--measure: expected link or motor, got '" + a.measure + "'");
  o.measure_motor = a.measure == "motor";
  o.payload_frame = a.payload_frame;
  if (given(a.duration)) o.duration = a.duration;
  if (given(a.settle)) {
    if (!(a.settle >= 0)) throw Error("--settle: " + format_number(a.settle) + " s (must not be negative)");
    o.settle = a.settle;
  }
  if (!a.shape.empty()) o.shaper = response::parse_shaper(a.shape);
  if (given(a.shape_freq)) o.shape_f_hz = a.shape_freq;
  if (given(a.shape_zeta)) o.shape_zeta = a.shape_zeta;
  if ((given(a.shape_freq) || given(a.shape_zeta)) && o.shaper == response::Shaper::None)
    throw Error("--shape-freq and --shape-zeta need --shape zv or --shape zvd");
  // Operating points: one pose or a list of them (a sweep), one payload or a list.
  std::vector<Eigen::VectorXd> poses;
  if (!a.q0.empty())
    for (const std::string& pose : split(a.q0, ';')) poses.push_back(parse_q(model, pose));
  std::vector<double> masses;
  if (!a.payload.empty()) masses = parse_numbers(a.payload, "--payload");
  for (double m : masses)
    if (m < 0) throw Error("--payload: " + format_number(m) + " kg (a mass must not be negative)");
  if (poses.size() > 1 && masses.size() > 1) throw Error("--q0 and --payload: sweep one of them at a time");
  if (!poses.empty()) o.q0 = poses.front();
  if (!masses.empty()) o.payload = masses.front();
  const bool sweeping = poses.size() > 1 || masses.size() > 1;
  if (a.excite.empty() && !a.modes) throw Error("response: give --excite SPEC (or --modes for the modes alone)");
  if (!a.excite.empty()) o.excitation = response::parse_excitation(a.excite);

  const response::Result r = a.modes || a.excite.empty() ? response::analyse(model, o) : response::run(model, o);
  std::vector<response::SweepPoint> sweep;
  if (sweeping) sweep = response::sweep(model, o, poses.size() > 1 ? poses : std::vector<Eigen::VectorXd>{},
                                        masses.size() > 1 ? masses : std::vector<double>{});
  const std::string dir = a.output_dir.empty() ? "out/response" : a.output_dir;
  const std::vector<std::string> files = response::write_outputs(r, dir, sweep);
  if (a.json) {
    std::cout << response::to_json(r, sweep);
  } else {
    for (const std::string& p : payloads) std::printf("payload: %s\n", p.c_str());
    print_summary(r, sweep, files, dir);
  }
  return 0;
}

}  // namespace

void add_response(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("response", "Dynamic response test of a joint loop: excitation, time and frequency response, modes");
  auto a = std::make_shared<ResponseArgs>();
  sub->add_option("MODEL", a->model, "Robot file (.urdf, .yaml) or scene file (a .yaml with robots)")->required();
  sub->add_option("--joint", a->joint, "Excite and measure this joint (an independent one)");
  sub->add_option("--tcp", a->tcp, "Excite and measure this frame along --direction instead");
  sub->add_option("--direction", a->direction, "x, y, z (translation) or rx, ry, rz (rotation), world axes (default x)");
  sub->add_option("--excite", a->excite,
                  "step:AMP, impulse:AMP, sine:F:AMP, chirp:F0:F1:AMP, prbs:AMP or multisine:F0:F1:AMP (Hz; rad, m, N m or N)");
  sub->add_option("--input", a->input, "reference (default), torque or force (an external load)");
  sub->add_option("--measure", a->measure, "link (default) or motor: which side of an elastic joint is measured");
  sub->add_flag("--modes", a->modes, "Only linearise the loop and report its modes (no simulation)");
  sub->add_option("--elastic", a->elastic,
                  "Make joints elastic: NAME=STIFFNESS:DAMPING:MOTOR_INERTIA,... (N m/rad, N m s/rad, kg m^2 at the joint)");
  sub->add_option("--controller", a->controller, "pd (default) or computed-torque");
  sub->add_option("--kp", a->kp, "Stiffness gain: one value for every joint, or NAME=V,...");
  sub->add_option("--kd", a->kd, "Damping gain: one value for every joint, or NAME=V,...");
  sub->add_option("--omega", a->omega, "Default gains' natural frequency, rad/s (default 30)");
  sub->add_option("--zeta", a->zeta, "Default gains' damping ratio (default 0.7)");
  sub->add_option("--q0", a->q0, "Operating point: V1,V2,... or NAME=V,...; several separated by ';' sweep them");
  sub->add_option("--gravity", a->gravity, "on (default) or off");
  sub->add_option("--payload", a->payload, "Payload mass at the TCP, kg; a list (0,2,5) sweeps it");
  sub->add_option("--payload-frame", a->payload_frame, "Frame that carries the payload (default: --tcp, else the first end effector)");
  sub->add_option("--duration", a->duration, "Seconds of excitation (default 2)");
  sub->add_option("--settle", a->settle, "Seconds simulated after the excitation (default 1; 0 for step and impulse)");
  sub->add_option("--dt", a->dt, "Simulation step in seconds (default 0.001)");
  sub->add_option("--joint-damping", a->joint_damping, "Viscous damping on every joint, N m s/rad");
  sub->add_option("--shape", a->shape, "Input-shape the excitation: zv or zvd (against the mode of largest participation)");
  sub->add_option("--shape-freq", a->shape_freq, "The mode to shape against, Hz (default: the mode of largest participation)");
  sub->add_option("--shape-zeta", a->shape_zeta, "Its damping ratio (default: the mode's)");
  sub->add_option("-o,--output-dir", a->output_dir, "Output folder (default out/response)");
  sub->add_flag("--json", a->json, "Print response.json");
  bind_run(sub, action, a, run_response);
}

}  // namespace klimt::cli
