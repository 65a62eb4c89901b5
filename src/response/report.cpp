// response.json and the CSV files of a response test, and the folder they go into.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "response/internal.hpp"
#include "response/plots.hpp"

namespace klimt::response {
namespace {

using nlohmann::json;

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json number(const std::optional<double>& v) { return v ? number(*v) : json(nullptr); }

json step_json(const StepMetrics& s) {
  return {{"from", s.from},
          {"to", number(s.to)},
          {"final", s.final},
          {"steady_state_error", number(s.steady_state_error)},
          {"rise_time", number(s.rise_time)},
          {"peak_time", number(s.peak_time)},
          {"overshoot", number(s.overshoot)},
          {"settling_time", number(s.settling_time)}};
}

json residual_json(const ResidualVibration& r) {
  return {{"t_stop", r.t_stop},
          {"peak_amplitude", r.peak_amplitude},
          {"dominant_frequency", number(r.dominant_frequency)},
          {"decay_time", number(r.decay_time)}};
}

json modes_json(const std::vector<Mode>& modes) {
  json out = json::array();
  for (const Mode& m : modes) {
    json shape = json::object();
    for (const auto& [name, value] : m.shape) shape[name] = value;
    json mj = {{"f_hz", m.f_hz}, {"damping_ratio", number(m.damping_ratio)}, {"participation", m.participation}, {"shape", shape}};
    if (m.unstable) mj["unstable"] = true;
    if (m.f_hz > 0 && !m.unstable) {
      mj["f_discrete_hz"] = number(m.f_discrete_hz);
      mj["warp"] = number(m.f_discrete_hz / m.f_hz - 1);
    }
    out.push_back(mj);
  }
  return out;
}

json peaks_json(const std::vector<Peak>& peaks) {
  json out = json::array();
  for (const Peak& p : peaks) out.push_back({{"f_hz", p.f_hz}, {"magnitude_db", p.magnitude_db}});
  return out;
}

// At most `count` points, spread evenly over log frequency (all of them when there are fewer).
std::vector<size_t> thinned(const std::vector<FrequencyPoint>& points, size_t count) {
  std::vector<size_t> out;
  if (points.size() <= count) {
    for (size_t i = 0; i < points.size(); ++i) out.push_back(i);
    return out;
  }
  const double a = std::log(points.front().f_hz), b = std::log(points.back().f_hz);
  size_t i = 0;
  for (size_t k = 0; k < count; ++k) {
    const double f = std::exp(a + (b - a) * static_cast<double>(k) / static_cast<double>(count - 1));
    while (i + 1 < points.size() && std::abs(std::log(points[i + 1].f_hz) - std::log(f)) <= std::abs(std::log(points[i].f_hz) - std::log(f))) ++i;
    if (out.empty() || out.back() != i) out.push_back(i);
  }
  return out;
}

json db_deg(std::complex<double> H) { return {20 * std::log10(std::abs(H)), std::arg(H) * 180 / M_PI}; }

}  // namespace

std::string to_json(const Result& r, const std::vector<SweepPoint>& sweep) {
  const Options& o = r.options;
  const LinearModel& L = r.linear;
  json report;
  report["model"] = r.model_name;
  report["source"] = r.source;
  const int nv = static_cast<int>(L.kp.size());
  json q0 = json::object(), r0 = json::object(), kp = json::object(), kd = json::object();
  for (int iv = 0; iv < nv; ++iv) {
    q0[L.coordinates[iv]] = L.q0[iv];
    r0[L.coordinates[iv]] = L.r0[iv];
    kp[L.coordinates[iv]] = L.kp[iv];
    kd[L.coordinates[iv]] = L.kd[iv];
  }
  json motors = json::object();
  for (size_t k = nv; k < L.coordinates.size(); ++k) motors[L.coordinates[k]] = L.x0[static_cast<int>(k)];
  report["loop"] = {{"controller", r.controller},
                    {"kp", kp},
                    {"kd", kd},
                    {"gravity", o.gravity},
                    {"joint_damping", o.joint_damping ? json(*o.joint_damping) : json(nullptr)},
                    {"payload", o.payload > 0 ? json{{"mass", o.payload}, {"frame", o.payload_frame.empty() ? (o.tcp.empty() ? json(nullptr) : json(o.tcp)) : json(o.payload_frame)}} : json(nullptr)},
                    {"q0", q0},
                    {"reference_at_rest", r0},
                    {"motors_at_rest", motors}};
  json where = o.joint.empty() ? json{{"tcp", o.tcp}, {"direction", to_string(o.direction)}} : json{{"joint", o.joint}};
  where["input"] = to_string(o.input);
  where["output"] = o.joint.empty() ? "tcp " + std::string(to_string(o.direction)) : (o.measure_motor ? "motor" : "link");
  where["excitation"] = to_string(o.excitation);
  where["reference_derivatives"] = L.derivatives;
  where["commanded"] = L.commanded;
  report["excitation"] = where;
  report["modes"] = modes_json(r.modes);
  json anti = json::array();
  for (double f : r.antiresonances_hz) anti.push_back(f);
  report["antiresonances_model_hz"] = anti;
  // The integrator: semi-implicit Euler, how far it moves the modes.
  json warp = json::array();
  for (const Mode& m : r.modes)
    if (m.f_hz > 0 && !m.unstable)
      warp.push_back({{"f_hz", m.f_hz}, {"f_discrete_hz", number(m.f_discrete_hz)}, {"relative", number(m.f_discrete_hz / m.f_hz - 1)}});
  report["integrator"] = {{"method", "semi-implicit Euler (Bullet btMultiBody): v+ = v + dt a(x, v), x+ = x + dt v+"},
                          {"dt", L.dt},
                          {"warp_formula", "an undamped mode at f rings at asin(pi f dt) / (pi dt)"},
                          {"warp", warp}};
  if (!r.t.empty()) {
    report["simulation"] = {{"duration", r.simulated},
                            {"steps", r.steps},
                            {"wall_time", r.wall_time},
                            {"real_time_factor", r.wall_time > 0 ? json(r.simulated / r.wall_time) : json(nullptr)}};
    json sat = json::array();
    for (const sim::Recording::Saturation& e : r.saturations)
      sat.push_back({{"t", e.t}, {"joint", e.joint}, {"tau_wanted", e.tau_wanted}, {"limit", e.limit}});
    report["simulation"]["saturations"] = sat;
    json td = json::object();
    td["step"] = r.step ? step_json(*r.step) : json(nullptr);
    td["residual_vibration"] = r.residual ? residual_json(*r.residual) : json(nullptr);
    td["residual_vibration"]["frame"] = r.tcp_frame;
    td["residual_vibration_output"] = r.residual_output ? residual_json(*r.residual_output) : json(nullptr);
    report["time_domain"] = td;
  }
  if (r.frequency) {
    const FrequencyEstimate& fe = *r.frequency;
    json points = json::array();
    for (size_t i : thinned(fe.points, 400)) {
      const FrequencyPoint& p = fe.points[i];
      const json c = db_deg(frequency_response(L, p.f_hz, false)), d = db_deg(frequency_response(L, p.f_hz, true));
      points.push_back({{"f_hz", p.f_hz},
                        {"magnitude_db", p.magnitude_db},
                        {"phase_deg", p.phase_deg},
                        {"coherence", number(p.coherence)},
                        {"model_db", c[0]},
                        {"model_deg", c[1]},
                        {"discrete_db", d[0]},
                        {"discrete_deg", d[1]}});
    }
    report["frequency_response"] = points;
    report["frequency_estimate"] = {{"method", fe.method},
                                    {"segment", fe.segment},
                                    {"averages", fe.averages},
                                    {"band_hz", {r.f_lo, r.f_hi}},
                                    {"points", fe.points.size()}};
    report["bandwidth_hz"] = number(r.bandwidth_hz);
    report["resonances"] = peaks_json(r.resonances);
    report["antiresonances"] = peaks_json(r.dips);
    auto dev = [](const std::optional<Result::Deviation>& d) {
      return d ? json{{"max_db", d->max_db}, {"max_deg", d->max_deg}, {"points", d->points}} : json(nullptr);
    };
    report["linearisation_vs_simulation"] = {{"continuous", dev(r.vs_continuous)}, {"discrete", dev(r.vs_discrete)}};
  }
  if (!r.shaper.empty()) {
    json impulses = json::array();
    for (const Impulse& i : r.shaper) impulses.push_back({{"t", i.t}, {"amplitude", i.amplitude}});
    json sh = {{"shaper", to_string(o.shaper)}, {"f_hz", r.shaper_f_hz}, {"zeta", r.shaper_zeta}, {"impulses", impulses}};
    if (r.residual && r.residual_unshaped) {
      sh["residual_unshaped"] = residual_json(*r.residual_unshaped);
      sh["residual_shaped"] = residual_json(*r.residual);
      sh["reduction"] = r.residual_unshaped->peak_amplitude > 0 ? json(1 - r.residual->peak_amplitude / r.residual_unshaped->peak_amplitude) : json(nullptr);
    }
    if (r.residual_output && r.residual_output_unshaped) {
      sh["residual_output_unshaped"] = residual_json(*r.residual_output_unshaped);
      sh["residual_output_shaped"] = residual_json(*r.residual_output);
      sh["reduction_output"] = r.residual_output_unshaped->peak_amplitude > 0
                                   ? json(1 - r.residual_output->peak_amplitude / r.residual_output_unshaped->peak_amplitude)
                                   : json(nullptr);
    }
    report["shaping"] = sh;
  }
  if (!sweep.empty()) {
    json sw = json::array();
    for (const SweepPoint& p : sweep) {
      json q = json::object();
      for (int iv = 0; iv < p.q0.size() && iv < nv; ++iv) q[L.coordinates[iv]] = p.q0[iv];
      sw.push_back({{"q0", q}, {"payload", p.payload}, {"modes", modes_json(p.modes)}});
    }
    report["sweep"] = sw;
  }
  return report.dump(1) + "\n";
}

std::string to_csv(const Result& r) {
  std::ostringstream out;
  out.precision(10);
  out << "t,u,y,tcp_x,tcp_y,tcp_z";
  const bool shaped = !r.y_unshaped.empty();
  if (shaped) out << ",y_unshaped";
  out << '\n';
  for (size_t k = 0; k < r.t.size(); ++k) {
    out << r.t[k] << ',' << r.u[k] << ',' << r.y[k] << ',' << r.tcp[k].x() << ',' << r.tcp[k].y() << ',' << r.tcp[k].z();
    if (shaped) out << ',' << (k < r.y_unshaped.size() ? r.y_unshaped[k] : std::nan(""));
    out << '\n';
  }
  return out.str();
}

namespace {

std::string frequency_csv(const Result& r) {
  std::ostringstream out;
  out.precision(10);
  out << "f_hz,magnitude_db,phase_deg,coherence,model_db,model_deg,discrete_db,discrete_deg\n";
  for (const FrequencyPoint& p : r.frequency->points) {
    const std::complex<double> c = frequency_response(r.linear, p.f_hz, false), d = frequency_response(r.linear, p.f_hz, true);
    out << p.f_hz << ',' << p.magnitude_db << ',' << p.phase_deg << ',' << (p.coherence ? *p.coherence : std::nan("")) << ','
        << 20 * std::log10(std::abs(c)) << ',' << std::arg(c) * 180 / M_PI << ',' << 20 * std::log10(std::abs(d)) << ','
        << std::arg(d) * 180 / M_PI << '\n';
  }
  return out.str();
}

// The shaped reference as a joint position input (`klimt simulate --position-input`): every
// independent joint at every step of the excitation.
std::string shaped_input_csv(const Result& r) {
  const LinearModel& L = r.linear;
  const int nv = static_cast<int>(L.kp.size());
  std::ostringstream out;
  out.precision(12);
  out << "t";
  for (int iv = 0; iv < nv; ++iv) out << ',' << L.coordinates[iv];
  out << '\n';
  const int j = [&] {
    for (int iv = 0; iv < nv; ++iv)
      if (L.coordinates[iv] == r.options.joint) return iv;
    return -1;
  }();
  for (size_t k = 0; k < r.t.size(); ++k) {
    out << r.t[k];
    for (int iv = 0; iv < nv; ++iv) out << ',' << L.r0[iv] + (iv == j ? r.u[k] : 0.0);
    out << '\n';
  }
  return out.str();
}

}  // namespace

std::vector<std::string> write_outputs(const Result& r, const std::string& dir, const std::vector<SweepPoint>& sweep) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir + ": cannot create the output folder: " + ec.message());
  std::vector<std::string> files;
  auto write = [&](const std::string& name, const std::string& text) {
    write_file_atomically((std::filesystem::path(dir) / name).string(), text);
    files.push_back(name);
  };
  if (!r.t.empty()) write("response.csv", to_csv(r));
  if (r.frequency) write("frequency_response.csv", frequency_csv(r));
  if (!r.shaper.empty() && !r.options.joint.empty() && r.options.input == Input::Reference)
    write("shaped_input.csv", shaped_input_csv(r));
  for (const std::string& f : detail::write_plots(r, sweep, dir)) files.push_back(f);
  files.push_back("response.json");
  write_file_atomically((std::filesystem::path(dir) / "response.json").string(), to_json(r, sweep));
  return files;
}

}  // namespace klimt::response
