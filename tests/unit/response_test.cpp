// Dynamic response testing against closed forms: a single joint of inertia I under PD (rise,
// peak, overshoot, settling, residual vibration of the second-order system; its frequency
// response (kd s + kp) / (I s^2 + kd s + kp)); the simulated response against the discrete-time
// linearisation; a two-link arm's modes against the eigenvalues of M(q)^-1 Kp; the gravity
// stiffness against differences of rnea; an elastic joint's antiresonance sqrt(k / I) and
// resonance sqrt(k (1/I + 1/Jm)) in the modes and in the simulated response; input shaping.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/response.hpp"
#include "response/internal.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

using response::Excitation;
using response::Input;

// A disk of inertia I about the vertical z axis (gravity does no work on it), with a tip 0.5 m out.
std::string disk_yaml(double I, const std::string& elastic = "") {
  const std::string side = format_number(I / 2 + 0.01);
  return "name: disk\nlinks:\n  - {name: disk, joint: {type: revolute, axis: [0, 0, 1]" + elastic +
         "}, inertial: {mass: 1, com: [0, 0, 0], inertia: [" + side + ", " + side + ", " + format_number(I) +
         ", 0, 0, 0]}, successors: [{name: tip, origin: {xyz: [0.5, 0, 0]}}]}\nbases: [{name: disk}]\n"
         "end_effectors: [{name: tip, kind: RTCP}]\n";
}

Model disk(double I, const std::string& elastic = "") { return compile(read_yaml_robot(disk_yaml(I, elastic), "disk.yaml")); }

// The unit step response of w^2 / (s^2 + 2 zeta w s + w^2).
double second_order_step(double t, double w, double zeta) {
  const double wd = w * std::sqrt(1 - zeta * zeta);
  return 1 - std::exp(-zeta * w * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
}

// The first time the closed-form step response reaches `level` (bisection on its first rise).
double first_reach(double level, double w, double zeta) {
  double a = 0, b = M_PI / (w * std::sqrt(1 - zeta * zeta));  // the first peak
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    (second_order_step(m, w, zeta) < level ? a : b) = m;
  }
  return 0.5 * (a + b);
}

// The closed form's 2 % settling time: the last exit from the band, found on a fine grid and
// refined by bisection.
double settling(double w, double zeta) {
  double last = 0;
  const double h = 1e-5;
  for (double t = 0; t < 20 / (zeta * w); t += h)
    if (std::abs(second_order_step(t, w, zeta) - 1) > 0.02) last = t;
  double a = last, b = last + h;
  for (int i = 0; i < 60; ++i) {
    const double m = 0.5 * (a + b);
    (std::abs(second_order_step(m, w, zeta) - 1) > 0.02 ? a : b) = m;
  }
  return 0.5 * (a + b);
}

response::Options pd_options(double I, double w, double zeta) {
  response::Options o;
  o.joint = "disk";
  o.kp = {{"", I * w * w}};
  o.kd = {{"", 2 * zeta * w * I}};
  return o;
}

class Response : public test::Fixture {};

TEST_F(Response, StepOfASingleJointUnderPdIsTheSecondOrderSystem) {
  const double I = 0.4, w = 10, zeta = 0.3, A = 0.1;
  const Model m = disk(I);
  response::Options o = pd_options(I, w, zeta);
  o.excitation = response::parse_excitation("step:0.1");
  o.duration = 4;
  const response::Result r = response::run(m, o);
  ASSERT_TRUE(r.step);
  const response::StepMetrics& s = *r.step;
  const double wd = w * std::sqrt(1 - zeta * zeta);
  const double overshoot = 100 * std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta));
  ASSERT_TRUE(s.overshoot && s.rise_time && s.peak_time && s.settling_time);
  EXPECT_NEAR(*s.overshoot / overshoot, 1, 0.01) << *s.overshoot << " vs " << overshoot;
  const double rise = first_reach(0.9, w, zeta) - first_reach(0.1, w, zeta);
  EXPECT_NEAR(*s.rise_time / rise, 1, 0.01) << *s.rise_time << " vs " << rise;
  EXPECT_NEAR(*s.peak_time / (M_PI / wd), 1, 0.01) << *s.peak_time;
  const double ts = settling(w, zeta);
  EXPECT_NEAR(*s.settling_time / ts, 1, 0.01) << *s.settling_time << " vs " << ts;
  EXPECT_NEAR(s.final, A, 1e-6);
  EXPECT_NEAR(s.steady_state_error, 0, 1e-6);
  // The ringing after the step: the damped frequency and the envelope's time constant.
  ASSERT_TRUE(r.residual_output && r.residual_output->dominant_frequency && r.residual_output->decay_time);
  EXPECT_NEAR(*r.residual_output->dominant_frequency / (wd / (2 * M_PI)), 1, 0.01) << *r.residual_output->dominant_frequency;
  EXPECT_NEAR(*r.residual_output->decay_time * zeta * w, 1, 0.02) << *r.residual_output->decay_time;
  EXPECT_NEAR(r.residual_output->peak_amplitude, A, 1e-5);
  // The TCP rings with it, 0.5 m out.
  ASSERT_TRUE(r.residual && r.residual->dominant_frequency);
  EXPECT_NEAR(*r.residual->dominant_frequency / (wd / (2 * M_PI)), 1, 0.01);
  // One mode: sqrt(kp / I) with the damping ratio of the gains.
  ASSERT_EQ(r.modes.size(), 1u);
  EXPECT_NEAR(r.modes[0].f_hz, w / (2 * M_PI), 1e-12);
  EXPECT_NEAR(*r.modes[0].damping_ratio, zeta, 1e-12);
}

TEST_F(Response, ChirpResponseOfAPdJointIsTheClosedForm) {
  // A reference chirp feeds its own velocity: (kd s + kp) / (I s^2 + kd s + kp).
  const double I = 0.4, w = 2 * M_PI * 5, zeta = 0.2;
  const double kp = I * w * w, kd = 2 * zeta * w * I;
  const Model m = disk(I);
  response::Options o = pd_options(I, w, zeta);
  o.excitation = response::parse_excitation("chirp:0.5:20:0.01");
  o.duration = 40;
  const response::Result r = response::run(m, o);
  ASSERT_TRUE(r.frequency);
  EXPECT_EQ(r.frequency->method, "h1-welch-hann");
  int checked = 0;
  for (const response::FrequencyPoint& p : r.frequency->points) {
    if (p.f_hz < 1 || p.f_hz > 2 * w / (2 * M_PI)) continue;
    const std::complex<double> s(0, 2 * M_PI * p.f_hz);
    const std::complex<double> H = (kd * s + kp) / (I * s * s + kd * s + kp);
    double dphase = p.phase_deg - std::arg(H) * 180 / M_PI;
    dphase -= 360 * std::round(dphase / 360);
    EXPECT_NEAR(p.magnitude_db, 20 * std::log10(std::abs(H)), 0.5) << p.f_hz << " Hz";
    EXPECT_NEAR(dphase, 0, 3) << p.f_hz << " Hz";
    ASSERT_TRUE(p.coherence);
    EXPECT_GT(*p.coherence, 0.99) << p.f_hz << " Hz";
    ++checked;
  }
  EXPECT_GT(checked, 20);
  // The linearisation is that closed form.
  for (double f : {0.3, 2.0, 5.0, 11.0}) {
    const std::complex<double> s(0, 2 * M_PI * f);
    const std::complex<double> H = (kd * s + kp) / (I * s * s + kd * s + kp);
    EXPECT_LT(std::abs(response::frequency_response(r.linear, f, false) - H), 1e-12 * std::abs(H));
  }
  // Its resonance peak: where |H| is largest, found from the estimate.
  ASSERT_FALSE(r.resonances.empty());
  double best = 0, f_best = 0;
  for (double f = 0.5; f < 20; f += 1e-4) {
    const std::complex<double> s(0, 2 * M_PI * f);
    const double mag = std::abs((kd * s + kp) / (I * s * s + kd * s + kp));
    if (mag > best) best = mag, f_best = f;
  }
  EXPECT_NEAR(r.resonances.front().f_hz / f_best, 1, 0.02);
  ASSERT_TRUE(r.bandwidth_hz);
}

TEST_F(Response, SimulationIsTheDiscreteLinearisation) {
  // A multisine (whole periods, no window) measures the loop as Bullet integrates it: the
  // semi-implicit Euler transfer function of the linearisation.
  const double I = 0.4, w = 2 * M_PI * 8, zeta = 0.15;
  const Model m = disk(I);
  response::Options o = pd_options(I, w, zeta);
  o.excitation = response::parse_excitation("multisine:1:100:0.01");
  o.duration = 12;
  o.dt = 2e-3;  // a coarse step, so that the integrator's warp shows
  const response::Result r = response::run(m, o);
  ASSERT_TRUE(r.frequency && r.vs_discrete && r.vs_continuous);
  EXPECT_EQ(r.frequency->method, "periodic-average");
  EXPECT_GT(r.vs_discrete->points, 50);
  EXPECT_LT(r.vs_discrete->max_db, 0.1);
  EXPECT_LT(r.vs_discrete->max_deg, 1.0);
  // The continuous model is further away than the discrete one, by the integrator's warp.
  EXPECT_GT(r.vs_continuous->max_deg, r.vs_discrete->max_deg);
  ASSERT_EQ(r.modes.size(), 1u);
  const double x = w * o.dt / 2;
  EXPECT_NEAR(r.modes[0].f_discrete_hz, std::asin(x) / (M_PI * o.dt), 1e-12);
}

TEST_F(Response, SineDwellMeasuresOneFrequency) {
  const double I = 0.4, w = 2 * M_PI * 5, zeta = 0.3;
  const Model m = disk(I);
  response::Options o = pd_options(I, w, zeta);
  o.excitation = response::parse_excitation("sine:3:0.01");
  o.duration = 6;
  const response::Result r = response::run(m, o);
  ASSERT_TRUE(r.frequency);
  ASSERT_EQ(r.frequency->points.size(), 1u);
  const response::FrequencyPoint& p = r.frequency->points[0];
  const std::complex<double> H = response::frequency_response(r.linear, 3, true);
  EXPECT_NEAR(p.magnitude_db, 20 * std::log10(std::abs(H)), 0.01);
  EXPECT_NEAR(p.phase_deg, std::arg(H) * 180 / M_PI, 0.1);
  EXPECT_GT(*p.coherence, 0.9999);
}

// A two-link arm in the horizontal plane (both axes vertical).
constexpr double m1 = 3, m2 = 2, l1 = 0.6, lc1 = 0.3, lc2 = 0.25, I1 = 0.09, I2 = 0.04;
Model two_link(const std::string& axis = "[0, 0, 1]") {
  const std::string y = R"(
name: two_link
links:
  - {name: upper, joint: {type: revolute, axis: AXIS}, inertial: {mass: 3, com: [0.3, 0, 0], inertia: [0.05, 0.09, 0.09, 0, 0, 0]},
     successors: [{name: fore, origin: {xyz: [0.6, 0, 0]}}]}
  - {name: fore, joint: {type: revolute, axis: AXIS}, inertial: {mass: 2, com: [0.25, 0, 0], inertia: [0.02, 0.04, 0.04, 0, 0, 0]},
     successors: [{name: hand, origin: {xyz: [0.5, 0, 0]}}]}
bases: [{name: upper, origin: {xyz: [0, 0, 1]}}]
end_effectors: [{name: hand, kind: RTCP}]
)";
  std::string text = y;
  for (size_t p; (p = text.find("AXIS")) != std::string::npos;) text.replace(p, 4, axis);
  return compile(read_yaml_robot(text, "two_link.yaml"));
}

// M(q) of the planar two-link arm, the textbook closed form.
Eigen::Matrix2d two_link_mass(double q2) {
  Eigen::Matrix2d M;
  const double c = std::cos(q2);
  M(0, 0) = I1 + I2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c);
  M(0, 1) = M(1, 0) = I2 + m2 * (lc2 * lc2 + l1 * lc2 * c);
  M(1, 1) = I2 + m2 * lc2 * lc2;
  return M;
}

TEST_F(Response, TwoLinkModesAreTheEigenvaluesOfMinvKp) {
  const Model m = two_link();
  for (double q2 : {0.0, 0.7, 1.9, -2.4}) {
    response::Options o;
    o.joint = "upper";
    o.kp = {{"upper", 400}, {"fore", 150}};
    o.kd = {{"", 0}};
    o.q0 = Eigen::Vector2d(0.3, q2);
    o.gravity = false;
    const response::Result r = response::analyse(m, o);
    const Eigen::Matrix2d A = two_link_mass(q2).inverse() * Eigen::Vector2d(400, 150).asDiagonal();
    Eigen::EigenSolver<Eigen::Matrix2d> es(A);
    std::vector<double> f;
    for (int i = 0; i < 2; ++i) f.push_back(std::sqrt(es.eigenvalues()[i].real()) / (2 * M_PI));
    std::sort(f.begin(), f.end());
    ASSERT_EQ(r.modes.size(), 2u);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(r.modes[i].f_hz / f[i], 1, 1e-9) << "q2 = " << q2 << " mode " << i;
      EXPECT_NEAR(*r.modes[i].damping_ratio, 0, 1e-12);
      EXPECT_EQ(r.modes[i].shape.size(), 2u);
    }
    // Computed torque with equal gains: every mode at omega.
    o.controller = sim::ControllerKind::ComputedTorque;
    o.kp.clear();
    o.kd.clear();
    o.omega = 25;
    o.zeta = 0.5;
    const response::Result ct = response::analyse(m, o);
    for (const response::Mode& md : ct.modes) {
      EXPECT_NEAR(md.f_hz / (25 / (2 * M_PI)), 1, 1e-9);
      EXPECT_NEAR(*md.damping_ratio, 0.5, 1e-9);
    }
  }
}

TEST_F(Response, TcpForceAndReferenceAlongADirection) {
  // The planar arm without gravity under PD: a step force F along y at the hand moves it by the
  // static compliance J_y Kp^-1 J_y' F; a step of the TCP reference along y moves it by the step.
  const Model m = two_link();
  const Eigen::Vector2d q0(0.3, 1.1);
  response::Options o;
  o.tcp = "hand";
  o.direction = response::Direction::Y;
  o.gravity = false;
  o.q0 = q0;
  o.kp = {{"upper", 400}, {"fore", 150}};
  o.kd = {{"upper", 40}, {"fore", 12}};
  o.input = Input::Force;
  o.excitation = response::parse_excitation("step:0.2");
  o.duration = 4;
  const response::Result r = response::run(m, o);
  Data d(m);
  fk(m, d, q0);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, 2);
  jacobian(m, d, find_frame(m, "hand"), Expressed::World, J);
  const Eigen::Vector2d Jy = J.row(1).transpose();
  const double compliance = Jy.dot(Eigen::Vector2d(Jy[0] / 400, Jy[1] / 150));
  ASSERT_TRUE(r.step);
  EXPECT_NEAR(r.step->final / (0.2 * compliance), 1, 2e-3) << r.step->final;
  // The same from the linearisation's static answer, exactly.
  EXPECT_NEAR(r.linear.c.dot(r.linear.K.lu().solve(r.linear.b0)) / compliance, 1, 1e-12);
  o.input = Input::Reference;
  o.excitation = response::parse_excitation("step:0.001");  // small: J and the direction hold
  const response::Result ref = response::run(m, o);
  // Two joints cannot move the hand along y alone: J+ d commands J_y J+ e_y of it (least squares
  // over translation and rotation), and the arm gets there.
  const double commanded = J.row(1).dot(J.completeOrthogonalDecomposition().pseudoInverse() * Eigen::VectorXd::Unit(6, 1));
  EXPECT_NEAR(ref.linear.commanded, commanded, 1e-12);
  EXPECT_NEAR(ref.step->to, 0.001 * commanded, 1e-15);
  EXPECT_NEAR(ref.step->final / (0.001 * commanded), 1, 1e-3);
  EXPECT_NEAR(ref.step->steady_state_error, 0, 1e-6);
}

TEST_F(Response, GravityStiffnessIsTheDerivativeOfTheGravityTorques) {
  // A vertical arm (axes along y) and the industrial arm: analytic against central differences.
  for (const Model& m : {two_link("[0, 1, 0]"), compile(load_robot(test::source_path("assets/robots/industrial6.yaml")))}) {
    Data d(m);
    std::mt19937 rng(3);
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd q = test::random_configuration(m, rng);
      const Eigen::MatrixXd K = response::gravity_stiffness(m, q, kGravity);
      Eigen::MatrixXd F(m.nv, m.nv);
      const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.nv);
      Eigen::VectorXd gp(m.nv), gm(m.nv);
      const double h = 1e-6;
      for (int j = 0; j < m.nv; ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        rnea(m, d, qp, zero, zero, gp);
        rnea(m, d, qm, zero, zero, gm);
        F.col(j) = (gp - gm) / (2 * h);
      }
      EXPECT_LT((K - F).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, F.cwiseAbs().maxCoeff())) << m.name;
      EXPECT_LT((K - K.transpose()).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, K.cwiseAbs().maxCoeff()));
    }
  }
}

TEST_F(Response, UnderGravityTheArmRestsAtTheOperatingPoint) {
  // PD under gravity: the reference is offset by Kp^-1 g, so the arm neither sags nor moves.
  const Model m = two_link("[0, 1, 0]");
  response::Options o;
  o.joint = "fore";
  o.omega = 20;
  o.q0 = Eigen::Vector2d(0.4, -0.6);
  o.excitation = response::parse_excitation("step:0.02");
  o.excitation.start = 0.5;
  o.duration = 3;
  const response::Result r = response::run(m, o);
  // Before the step the arm does not move.
  for (size_t k = 0; k < r.t.size() && r.t[k] < 0.5; ++k) ASSERT_LT(std::abs(r.y[k]), 1e-9) << r.t[k];
  // The gravity stiffness enters the modes: they differ from those without gravity.
  response::Options off = o;
  off.gravity = false;
  const response::Result r0 = response::analyse(m, off);
  EXPECT_GT(std::abs(r.modes[0].f_hz - r0.modes[0].f_hz), 1e-3);
  // And the steady state of the step is the linearisation's static answer.
  const Eigen::VectorXd x = r.linear.K.lu().solve(r.linear.b0);
  EXPECT_NEAR(r.step->final, 0.02 * r.linear.c.dot(x), 2e-5);
}

// The elastic joint: motor Jm behind a spring k to a link I, a weak PD on the motor keeping it
// near its place.
constexpr double kI = 1.0, kJm = 0.25, kK = 1000, kD = 0.3;
Model elastic_disk() {
  return disk(kI, ", elastic: {stiffness: 1000, damping: 0.3, motor_inertia: 0.25}");
}

TEST_F(Response, ElasticJointModesAreTheClosedForms) {
  const Model m = elastic_disk();
  ASSERT_EQ(m.motors.size(), 1u);
  response::Options o;
  o.joint = "disk";
  o.input = Input::Torque;
  o.measure_motor = true;
  o.kp = {{"", 0}};
  o.kd = {{"", 0}};
  response::Result r = response::analyse(m, o);
  ASSERT_EQ(r.modes.size(), 2u);
  EXPECT_EQ(r.modes[0].f_hz, 0);  // the free motor and link turning together
  const double resonance = std::sqrt(kK * (1 / kI + 1 / kJm)) / (2 * M_PI), anti = std::sqrt(kK / kI) / (2 * M_PI);
  EXPECT_NEAR(r.modes[1].f_hz / resonance, 1, 1e-9);
  EXPECT_NEAR(*r.modes[1].damping_ratio, kD * (1 / kI + 1 / kJm) / (2 * 2 * M_PI * resonance), 1e-9);
  ASSERT_EQ(r.antiresonances_hz.size(), 1u);
  EXPECT_NEAR(r.antiresonances_hz[0] / anti, 1, 1e-9);
  // With a PD on the motor: the quadratic of det(K - w^2 M) = 0.
  const double kp = 50;
  o.kp = {{"", kp}};
  r = response::analyse(m, o);
  const double a = kJm * kI, b = -(kK * kJm + (kK + kp) * kI), c = kp * kK;
  const double l1 = (-b - std::sqrt(b * b - 4 * a * c)) / (2 * a), l2 = (-b + std::sqrt(b * b - 4 * a * c)) / (2 * a);
  EXPECT_NEAR(r.modes[0].f_hz / (std::sqrt(l1) / (2 * M_PI)), 1, 1e-9);
  EXPECT_NEAR(r.modes[1].f_hz / (std::sqrt(l2) / (2 * M_PI)), 1, 1e-9);
  EXPECT_NEAR(r.antiresonances_hz[0] / anti, 1, 1e-9);
  // The shape of the high mode: motor and link in opposition, by the inverse ratio of inertias.
  double motor = 0, link = 0;
  for (const auto& [name, v] : r.modes[1].shape) (name == "disk:motor" ? motor : link) = v;
  EXPECT_LT(motor * link, 0);
}

TEST_F(Response, ElasticJointSimulatedResponseShowsItsResonances) {
  // A torque chirp on the motor, the motor's position measured (collocated): a dip at
  // sqrt(k / I), a peak at sqrt(k (1/I + 1/Jm)), both within 1 %.
  const Model m = elastic_disk();
  response::Options o;
  o.joint = "disk";
  o.input = Input::Torque;
  o.measure_motor = true;
  o.kp = {{"", 2}};
  o.kd = {{"", 1.5}};
  o.excitation = response::parse_excitation("chirp:1:40:0.5");
  o.duration = 60;
  const response::Result r = response::run(m, o);
  const double resonance = std::sqrt(kK * (1 / kI + 1 / kJm)) / (2 * M_PI), anti = std::sqrt(kK / kI) / (2 * M_PI);
  auto nearest = [](const std::vector<response::Peak>& peaks, double f) {
    double best = -1;
    for (const response::Peak& p : peaks)
      if (best < 0 || std::abs(p.f_hz - f) < std::abs(best - f)) best = p.f_hz;
    return best;
  };
  EXPECT_NEAR(nearest(r.resonances, resonance) / resonance, 1, 0.01) << nearest(r.resonances, resonance);
  EXPECT_NEAR(nearest(r.dips, anti) / anti, 1, 0.01) << nearest(r.dips, anti);
  // The mode the model predicts for this loop is the peak too.
  EXPECT_NEAR(r.modes.back().f_hz / resonance, 1, 0.01);
}

TEST_F(Response, ZvdShapingRemovesTheResidualVibration) {
  const double I = 0.4, w = 2 * M_PI * 2, zeta = 0.05;
  const Model m = disk(I);
  response::Options o = pd_options(I, w, zeta);
  o.excitation = response::parse_excitation("step:0.1");
  o.duration = 6;
  o.shaper = response::Shaper::Zvd;
  const response::Result nominal = response::run(m, o);
  ASSERT_TRUE(nominal.residual_output && nominal.residual_output_unshaped);
  EXPECT_NEAR(nominal.shaper_f_hz, 2, 1e-9);
  EXPECT_NEAR(nominal.shaper_zeta, zeta, 1e-9);
  const double removed = 1 - nominal.residual_output->peak_amplitude / nominal.residual_output_unshaped->peak_amplitude;
  EXPECT_GE(removed, 0.99) << removed;
  // The mode 15 % off the shaper's frequency, either way.
  for (double error : {0.85, 1.15}) {
    response::Options off = o;
    off.shape_f_hz = 2 / error;
    off.shape_zeta = zeta;
    const response::Result r = response::run(m, off);
    const double gone = 1 - r.residual_output->peak_amplitude / r.residual_output_unshaped->peak_amplitude;
    EXPECT_GE(gone, 0.90) << "frequency error " << error;
  }
  // ZV is less robust than ZVD.
  response::Options zv = o;
  zv.shaper = response::Shaper::Zv;
  zv.shape_f_hz = 2 / 1.15;
  zv.shape_zeta = zeta;
  const response::Result rz = response::run(m, zv);
  EXPECT_LT(1 - rz.residual_output->peak_amplitude / rz.residual_output_unshaped->peak_amplitude, 0.9);
}

TEST_F(Response, ShaperImpulsesCancelTheirMode) {
  for (double zeta : {0.0, 0.1, 0.3})
    for (response::Shaper s : {response::Shaper::Zv, response::Shaper::Zvd}) {
      const std::vector<response::Impulse> imp = response::shaper_impulses(s, 3, zeta);
      double sum = 0;
      std::complex<double> v = 0;
      const double w = 2 * M_PI * 3;
      for (const response::Impulse& i : imp) {
        sum += i.amplitude;
        v += i.amplitude * std::exp(std::complex<double>(zeta * w, w * std::sqrt(1 - zeta * zeta)) * i.t);
      }
      EXPECT_NEAR(sum, 1, 1e-12);
      EXPECT_LT(std::abs(v), 1e-12);
    }
}

TEST_F(Response, ExcitationsParseAndMeasure) {
  EXPECT_EQ(response::to_string(response::parse_excitation("chirp:0.5:40:0.01")), "chirp:0.5:40:0.01");
  EXPECT_EQ(response::parse_excitation("multisine:1:50:2").f1, 50);
  test::expect_error([] { response::parse_excitation("sine:3"); }, {"--excite 'sine:3'", "sine takes 2 values"});
  test::expect_error([] { response::parse_excitation("chirp:5:1:1"); }, {"end frequency 1 Hz"});
  test::expect_error([] { response::parse_excitation("wobble:1"); }, {"unknown excitation 'wobble'"});
  test::expect_error([] { response::parse_excitation("step:x"); }, {"'x' is not a finite number"});
  // The derivatives are the signal's own.
  for (const char* spec : {"sine:3:0.2", "chirp:0.5:20:0.1", "multisine:1:30:0.1"}) {
    const response::Signal s(response::parse_excitation(spec), 1e-3, 10);
    for (double t : {0.3, 2.2, 7.9}) {
      const double h = 1e-6;
      EXPECT_NEAR(s.rate(t), (s.value(t + h) - s.value(t - h)) / (2 * h), 1e-5 * std::max(1.0, std::abs(s.rate(t)))) << spec;
      EXPECT_NEAR(s.acceleration(t), (s.rate(t + h) - s.rate(t - h)) / (2 * h), 1e-4 * std::max(1.0, std::abs(s.acceleration(t))))
          << spec;
    }
  }
  // PRBS: +-A, as many of each within one over its period.
  const response::Signal p(response::parse_excitation("prbs:0.5"), 1e-3, 1.022);  // one period: 1023 steps
  double sum = 0;
  for (int k = 0; k < 1023; ++k) {
    EXPECT_EQ(std::abs(p.value(k * 1e-3)), 0.5);
    sum += p.value(k * 1e-3);
  }
  EXPECT_NEAR(std::abs(sum), 0.5, 1e-12);
}

TEST_F(Response, ElasticJointsReadWriteAndRefuseBadValues) {
  const Chain c = read_yaml_robot(disk_yaml(1, ", elastic: {stiffness: 2000, damping: 1, motor_inertia: 0.1}"), "disk.yaml");
  const Chain back = read_yaml_robot(write_yaml_robot(c), "back.yaml");
  EXPECT_TRUE(equal(c, back));
  ASSERT_TRUE(back.links[0].joint.elastic);
  EXPECT_EQ(back.links[0].joint.elastic->stiffness, 2000);
  const Model m = compile(back);
  EXPECT_EQ(m.joints[0].motor, 0);
  test::expect_error([] { disk(1, ", elastic: {stiffness: 0, motor_inertia: 0.1}"); }, {"disk.yaml", "stiffness is 0 (must be positive)"});
  test::expect_error([] { disk(1, ", elastic: {stiffness: 10, motor_inertia: -1}"); }, {"motor_inertia is -1 (must be positive)"});
  test::expect_error([] { disk(1, ", elastic: {stiffness: 10, damping: -2, motor_inertia: 1}"); }, {"damping is -2"});
  test::expect_error([] { disk(1, ", elastic: {stiffness: 10}"); }, {"elastic needs 'stiffness' and 'motor_inertia'"});
}

TEST_F(Response, ElasticDynamicsMatchTheSimulation) {
  // Spong's model in klimt's dynamics against Bullet: the same accelerations at a random state.
  const Model m = compile(read_yaml_robot(R"(
name: elastic_arm
links:
  - {name: upper, joint: {type: revolute, axis: [0, 1, 0], elastic: {stiffness: 3000, damping: 2, motor_inertia: 0.2}},
     inertial: {mass: 3, com: [0.3, 0, 0], inertia: [0.05, 0.09, 0.09, 0, 0, 0]}, successors: [{name: fore, origin: {xyz: [0.6, 0, 0]}}]}
  - {name: fore, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 2, com: [0.25, 0, 0], inertia: [0.02, 0.04, 0.04, 0, 0, 0]}}
bases: [{name: upper, origin: {xyz: [0, 0, 1]}}]
)", "elastic_arm.yaml"));
  sim::WorldOptions wo;
  wo.ground = false;
  wo.dt = 1e-4;
  sim::World w(m, wo);
  const Eigen::Vector2d q(0.3, -0.5), v(0.2, -0.1), tau(5, -2);
  const Eigen::VectorXd theta = Eigen::VectorXd::Constant(1, 0.31), theta_dot = Eigen::VectorXd::Constant(1, 0.5);
  w.set_state(q, v);
  w.set_motor_state(theta, theta_dot);
  w.set_torque(tau);
  w.step();
  Data d(m);
  Eigen::VectorXd a(2), th_dd(1);
  elastic_forward_dynamics(m, d, q, v, theta, theta_dot, tau, a, th_dd);
  // Semi-implicit Euler: the velocity change over one step is dt times the acceleration.
  EXPECT_LT(((w.v() - v) / wo.dt - a).norm(), 1e-6 * a.norm());
  EXPECT_NEAR((w.motor_v()[0] - theta_dot[0]) / wo.dt, th_dd[0], 1e-6 * std::abs(th_dd[0]));
  EXPECT_EQ(w.stats().motors, 1);
  // A spring too stiff for the step is refused.
  sim::WorldOptions coarse = wo;
  coarse.dt = 0.05;
  test::expect_error([&] { sim::World bad(m, coarse); }, {"joint 'upper': elastic", "too fast for the step"});
}

TEST_F(Response, TheResidualVibrationIsMeasuredAtTheMovingEnd) {
  // No end effector, and a last link that is a frame fixed to the root (as the ABB IRB 120's
  // URDF has 'base'): the vibration is measured at the tip, which the joints move.
  const Model m = compile(read_urdf(R"(<robot name="r">
  <link name="root"/>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="base"/>
  <joint name="j1" type="continuous"><parent link="root"/><child link="a"/><axis xyz="0 1 0"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="tip"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="fixed_base" type="fixed"><parent link="root"/><child link="base"/></joint>
</robot>)", "r.urdf"));
  ASSERT_EQ(m.bodies.back().name, "base");
  response::Options o;
  o.joint = "j1";
  const response::detail::Target t = response::detail::resolve_target(m, o);
  EXPECT_EQ(t.frame_name, "tip");
  EXPECT_EQ(t.frame.body, m.body_index("tip"));
}

}  // namespace
}  // namespace klimt
