// Dynamic response testing: a closed joint loop (PD or computed torque) excited on one joint or
// along one Cartesian direction of a TCP, simulated with Bullet, and measured in the time domain
// (rise, overshoot, settling, residual vibration) and the frequency domain (H1 estimate with
// coherence, bandwidth, resonances); the same loop linearised at its operating point gives the
// modes and the frequency response of the continuous and of the discrete (as integrated) system.
//
//   response::Options o;
//   o.joint = "a2";
//   o.excitation = response::parse_excitation("chirp:0.5:40:0.002");
//   o.duration = 20;
//   response::Result r = response::run(model, o);     // simulate and measure
//   response::write_outputs(r, "out/a2");              // response.json, response.csv, plots
//   response::LinearModel lin = response::linearise(model, o);
//   std::vector<response::Mode> m = response::modes(lin);
//
// The loop under test. Coordinates x = [q; theta]: the independent joint values, then one motor
// coordinate per elastic joint (Model::motors). Each joint's controller measures and drives its
// own coordinate, the motor for an elastic joint:
//   PD:               tau = Kp (r - x_m) + Kd (r' - x_m')
//   computed torque:  tau = (M(x_m) + J_m) (r'' + Kp (r - x_m) + Kd (r' - x_m')) + h(x_m, x_m')
// The operating point q0 is a rest of the loop: under gravity the reference is offset so that
// the arm rests at q0 (PD would otherwise sag), and the motors of elastic joints wind up their
// springs against gravity. The excitation s(t) moves the reference (r = r0 + dr s, dr = e_j for a
// joint, J+ d for a TCP direction d), or it is an external force (tau_motor += e_j s on a joint's
// actuator, tau_link += J' d s at the TCP). The reference's velocity and acceleration are the
// excitation's own derivatives where it has them (sine, chirp, multisine); step, impulse and
// PRBS are piecewise constant and feed none (their derivative is a Dirac): the loop seen by them
// is Kp / (M s^2 + Kd s + Kp) where a sine sees (Kd s + Kp) / (M s^2 + Kd s + Kp).
//
// Linearised at rest (v = 0: no Coriolis terms), the loop is
//   M_x x'' + D x' + K x = B(s) u,   y = C x,
// M_x = diag(M(q0), J_m); K = the gravity stiffness dg/dq (analytic, from the model) + springs +
// the controller's stiffness; D = joint damping + spring damping + the controller's damping.
// Bullet integrates semi-implicitly (v+ = v + dt a(x, v), x+ = x + dt v+), whose exact discrete
// transfer function is H(z) = C (M s_2(z) + D s_1(z) + K)^-1 B, s_1 = (z - 1)/(dt z),
// s_2 = (z - 1)^2/(dt^2 z): an undamped mode at omega rings at (2/dt) asin(omega dt/2), the
// integrator's frequency warp.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "klimt/dynamics.hpp"
#include "klimt/model.hpp"
#include "klimt/scene.hpp"
#include "klimt/sim.hpp"

namespace klimt::response {

// ---- Excitations ------------------------------------------------------------------------------

/// The signal s(t) that excites the loop. Amplitudes are in the input's unit (rad or m of the
/// reference, N m or N of a force); frequencies in Hz.
struct Excitation {
  enum class Kind {
    Step,       ///< s = A from `start` on
    Impulse,    ///< one step of height A / dt at `start`: the integral A (rad s, N m s)
    Sine,       ///< A sin(2 pi f0 t): sine dwell, measured at f0
    Chirp,      ///< logarithmic sweep from f0 to f1 over the duration, amplitude A
    Prbs,       ///< maximum-length pseudo-random binary sequence +-A, a new bit every step
    Multisine,  ///< periodic sum of sines on the lines between f0 and f1 (Schroeder phases), peak A
  };
  Kind kind = Kind::Step;
  double amplitude = 0;
  double f0 = 0, f1 = 0;
  double start = 0.1;  ///< s: when a step or an impulse comes (the loop rests before)
};

/// "step:AMP", "impulse:AMP", "sine:F:AMP", "chirp:F0:F1:AMP", "prbs:AMP", "multisine:F0:F1:AMP".
/// Throws klimt::Error naming the text and what was expected.
Excitation parse_excitation(const std::string& text);
/// The text parse_excitation reads back.
std::string to_string(const Excitation& excitation);
const char* to_string(Excitation::Kind kind);

/// An excitation made concrete for a run at step dt over `duration` seconds: its value and,
/// for the smooth ones, its derivatives at any time. No allocation after construction.
class Signal {
 public:
  Signal(const Excitation& excitation, double dt, double duration);
  double value(double t) const;
  double rate(double t) const;          ///< ds/dt; 0 for step, impulse and PRBS
  double acceleration(double t) const;  ///< d2s/dt2; 0 for step, impulse and PRBS
  /// Sine, chirp and multisine feed their derivatives to the reference.
  bool smooth() const;
  /// After this time the signal stays constant (at `duration` for the continuous ones, which end
  /// there and hold their last value).
  double stop_time() const;
  /// Multisine: its period and the frequencies of its lines; 0 and empty otherwise.
  double period() const { return period_; }
  const std::vector<double>& lines() const { return lines_hz_; }
  const Excitation& excitation() const { return excitation_; }

 private:
  Excitation excitation_;
  double dt_ = 0, duration_ = 0, period_ = 0, scale_ = 1;
  std::vector<double> lines_hz_, phases_;
  std::vector<signed char> bits_;
};

// ---- Time domain ------------------------------------------------------------------------------

/// The textbook figures of a step response, against the final value (the mean of the last 10 %
/// of the record); times from the step, interpolated between samples. Absent: not defined (no
/// change, never reached, still outside the band at the end).
struct StepMetrics {
  double from = 0, to = 0, final = 0;  ///< value before the step, target, final value
  double steady_state_error = 0;       ///< target - final
  std::optional<double> rise_time;     ///< 10 % to 90 % of the change, s
  std::optional<double> peak_time;     ///< s from the step to the largest value
  std::optional<double> overshoot;     ///< % of the change beyond the final value (0 when none)
  std::optional<double> settling_time; ///< s from the step until it stays inside the 2 % band
};

/// Step metrics of y(t) for a step at t0, the response running until t1. The one computation
/// of them in klimt: scene runs' step_response uses it too.
StepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& y, double t0, double t1,
                         double target);

/// The vibration left after a stop: r(t) = p(t) - p_final for t >= t_stop, p_final the mean of
/// the last 10 % of the record.
struct ResidualVibration {
  double t_stop = 0;
  double peak_amplitude = 0;                ///< max |r| (m, or the output's unit)
  std::optional<double> dominant_frequency; ///< Hz: the peak of r's spectrum
  std::optional<double> decay_time;         ///< s: time constant of the envelope exp(-t / tau)
};
/// Of a scalar signal.
ResidualVibration residual_vibration(const std::vector<double>& t, const std::vector<double>& y, double t_stop);
/// Of a point (a TCP): the amplitude is the distance, the spectrum that of all three axes.
ResidualVibration residual_vibration(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p, double t_stop);

// ---- Frequency domain ---------------------------------------------------------------------------

struct FrequencyPoint {
  double f_hz = 0;
  double magnitude_db = 0, phase_deg = 0;
  std::optional<double> coherence;  ///< 0..1; absent where one record gives no estimate of it
};

/// How a frequency response was estimated.
struct FrequencyEstimate {
  std::string method;  ///< "h1-welch-hann", "periodic-average", "sine-dwell", "step-derivative"
  double segment = 0;  ///< s per averaged segment (Welch, periodic); 0 otherwise
  int averages = 0;
  std::vector<FrequencyPoint> points;
};

/// H1 = S_yu / S_uu with Hann-windowed, half-overlapping segments of `segment_samples` (Welch), and
/// the coherence |S_yu|^2 / (S_uu S_yy); points between f_lo and f_hi where the input has power.
FrequencyEstimate h1_welch(const std::vector<double>& u, const std::vector<double>& y, double fs, int segment_samples,
                           double f_lo, double f_hi);
/// A periodic input (multisine): whole periods after `skip` samples averaged, no window, the
/// response at the excited lines (Hz).
FrequencyEstimate periodic_average(const std::vector<double>& u, const std::vector<double>& y, double fs,
                                   int period_samples, int skip, const std::vector<double>& lines_hz);
/// Sine dwell at f_hz: least-squares fits of a sine (and an offset) to u and y after `skip`
/// samples; the coherence is the share of y's variance that the fitted sine explains.
FrequencyEstimate sine_dwell(const std::vector<double>& u, const std::vector<double>& y, double fs, double f_hz, int skip);
/// Step or impulse: the ratio of the transforms of the differences of y and u over the record.
FrequencyEstimate step_derivative(const std::vector<double>& u, const std::vector<double>& y, double fs, double f_lo,
                                  double f_hi);

/// A peak (resonance) or a dip (antiresonance) of a magnitude curve.
struct Peak {
  double f_hz = 0, magnitude_db = 0;
};
/// Local maxima (or minima, `dips`) at least `prominence_db` above (below) the curve on both
/// sides, located by a parabola through the three points around each.
std::vector<Peak> find_peaks(const std::vector<FrequencyPoint>& points, bool dips = false, double prominence_db = 3);
/// The first frequency where the magnitude has fallen 3 dB below `reference_db` (default: its
/// value at the lowest point; the loop's static gain where it is known).
std::optional<double> bandwidth(const std::vector<FrequencyPoint>& points, std::optional<double> reference_db = std::nullopt);

// ---- Input, output, loop ------------------------------------------------------------------------

enum class Input { Reference, Torque, Force };
/// "reference", "torque", "force"; parse_input throws klimt::Error for anything else. Torque and
/// force are the same thing (an external load along the excited coordinate or direction).
const char* to_string(Input input);
Input parse_input(const std::string& text);

/// A Cartesian direction of a TCP, in world axes: translation along x, y, z or rotation about them.
enum class Direction { X, Y, Z, Rx, Ry, Rz };
const char* to_string(Direction direction);
Direction parse_direction(const std::string& text);

/// Input shaping of the excitation against one mode.
enum class Shaper { None, Zv, Zvd };
const char* to_string(Shaper shaper);
Shaper parse_shaper(const std::string& text);
/// The impulses of a shaper for a mode (f_hz, damping ratio): times from 0 and amplitudes that sum
/// to 1 (ZV: 2 impulses half a damped period apart; ZVD: 3).
struct Impulse {
  double t = 0, amplitude = 0;
};
std::vector<Impulse> shaper_impulses(Shaper shaper, double f_hz, double zeta);

struct Options {
  // The loop.
  sim::ControllerKind controller = sim::ControllerKind::Pd;
  double omega = 30, zeta = 0.7;  ///< the default gains (sim::default_gains)
  /// Gains per joint (name, value) replacing the defaults; an empty name: every joint.
  std::vector<std::pair<std::string, double>> kp, kd;
  /// N m s/rad on every joint in place of the file's (sim::WorldOptions::joint_damping); unset:
  /// each joint's own damping.
  std::optional<double> joint_damping;
  // The operating point.
  Eigen::VectorXd q0;  ///< independent coordinates; empty: the model's initial values
  bool gravity = true;
  double payload = 0;          ///< kg, a point mass at `payload_frame`
  std::string payload_frame;   ///< empty: the TCP (`tcp`, else the model's first end effector)
  // Where the loop is excited and measured.
  std::string joint;           ///< an independent joint; or
  std::string tcp;             ///< a frame, with `direction`
  Direction direction = Direction::X;
  Input input = Input::Reference;
  bool measure_motor = false;  ///< an elastic joint: measure its motor instead of its link
  Excitation excitation;
  double duration = 2;         ///< s of excitation
  double settle = -1;          ///< s simulated after it (residual vibration); < 0: automatic
  double dt = 1e-3;
  // Input shaping.
  Shaper shaper = Shaper::None;
  std::optional<double> shape_f_hz;  ///< the mode to shape against; absent: the one of largest |participation|
  std::optional<double> shape_zeta;  ///< its damping ratio; absent: the mode's
  std::string source;  ///< names the model in messages (the file)
};

/// The loop linearised at its operating point (see the top of this file).
struct LinearModel {
  std::vector<std::string> coordinates;  ///< joint names, then "NAME:motor" for the motors
  Eigen::MatrixXd M, D, K;  ///< n x n
  /// The input: B(s) = b0 + s b1 + s^2 b2 (a reference with its derivatives; a force is b0 alone).
  Eigen::VectorXd b0, b1, b2;
  /// False where b1 and b2 are zero: a force, or a piecewise-constant reference (step, impulse,
  /// PRBS), which feeds no derivatives.
  bool derivatives = true;
  Eigen::RowVectorXd c;  ///< the output y = c x
  /// What the reference commands at the output per unit of excitation: 1 for a joint, J_d J+ d for a
  /// TCP direction d (below 1 where an arm of fewer than six joints cannot move along d alone).
  double commanded = 1;
  double dt = 0;
  int input_coordinate = -1, output_coordinate = -1;  ///< when one coordinate each (else -1)
  Eigen::VectorXd q0, r0, x0;  ///< operating point: link values, reference, all coordinates
  Eigen::VectorXd dr;          ///< the reference's direction (nv): e_j, or J+ d for a TCP direction d
  Eigen::VectorXd kp, kd;      ///< the controller's gains (nv)
};

/// Linearises the loop of `options` for `model` (payloads already added). Throws klimt::Error
/// for an unknown or dependent joint, an unknown frame, a non-positive or non-finite gain, a joint
/// that cannot hold the operating point (kp = 0 under gravity).
LinearModel linearise(const Model& model, const Options& options);

/// The gravity stiffness dg/dq (nv x nv) at q: the derivative of the gravity torques of rnea,
/// analytic (from the joint axes and the subtrees' centres of mass). Couplings enter through
/// G' dg_all/dq_all G (their curvature is left out).
Eigen::MatrixXd gravity_stiffness(const Model& model, const Eigen::VectorXd& q, const Eigen::Vector3d& gravity);

struct Mode {
  double f_hz = 0;                     ///< undamped natural frequency
  std::optional<double> damping_ratio; ///< by modal projection (exact for classical damping); absent at f = 0
  bool unstable = false;               ///< a negative stiffness: the loop diverges along it (f_hz of |omega^2|)
  double f_discrete_hz = 0;            ///< where the discrete (integrated) system rings
  /// Its share of the static response y/u: (c phi)(psi' b) / (psi' M phi omega^2). The mode the
  /// excitation drives and the output sees most has the largest |participation|.
  double participation = 0;
  std::vector<std::pair<std::string, double>> shape;  ///< by coordinate, largest entry 1
};
/// The modes of the linearised loop, sorted by frequency: the generalized eigenproblem
/// K phi = omega^2 M phi (Eigen), damping ratios zeta = phi' D phi / (2 omega phi' M phi) with
/// left eigenvectors where K is not symmetric.
std::vector<Mode> modes(const LinearModel& model);
/// Antiresonances of a collocated input and output (one coordinate, e.g. a joint's actuator and
/// its own position): the natural frequencies with that coordinate held (Hz). Empty otherwise.
std::vector<double> antiresonances(const LinearModel& model);

/// The frequency response y/u at f_hz: continuous (H(i omega)) or, with `discrete`, that of the
/// semi-implicit Euler integration at model.dt.
std::complex<double> frequency_response(const LinearModel& model, double f_hz, bool discrete);

// ---- The experiment ---------------------------------------------------------------------------

struct Result {
  std::string model_name, source;
  Options options;
  std::string controller;
  LinearModel linear;
  std::vector<Mode> modes;
  std::vector<double> antiresonances_hz;
  // The record, every step: time, excitation, output (relative to the operating point).
  std::vector<double> t, u, y;
  std::vector<Eigen::Vector3d> tcp;  ///< TCP position relative to its rest, every step
  std::string tcp_frame;
  std::optional<StepMetrics> step;  ///< step excitations
  std::optional<ResidualVibration> residual;         ///< of the TCP (m)
  std::optional<ResidualVibration> residual_output;  ///< of the measured output y
  std::optional<FrequencyEstimate> frequency;
  std::vector<Peak> resonances, dips;
  std::optional<double> bandwidth_hz;
  double f_lo = 0, f_hi = 0;  ///< the band of the frequency response, Hz
  /// The simulated response against the linearisation's where the coherence is above 0.9: the
  /// largest magnitude (dB) and phase (deg) differences, continuous and discrete.
  struct Deviation {
    double max_db = 0, max_deg = 0;
    int points = 0;
  };
  std::optional<Deviation> vs_continuous, vs_discrete;
  // Input shaping: the same run without the shaper, and the shaper.
  std::vector<Impulse> shaper;
  double shaper_f_hz = 0, shaper_zeta = 0;
  std::optional<ResidualVibration> residual_unshaped, residual_output_unshaped;
  std::vector<double> y_unshaped;
  /// Where an actuator hit its effort limit (the response is then not that of the linear loop).
  std::vector<sim::Recording::Saturation> saturations;
  double wall_time = 0, simulated = 0;
  long steps = 0;
};

/// Runs the experiment: the payloads added to a copy of `model`, the linearisation and its modes,
/// the Bullet simulation of the loop under the excitation (sim::World and sim::Simulation),
/// the time- and frequency-domain metrics, and a second run without the shaper when one is
/// asked for. Throws klimt::Error for bad options: an excitation above the Nyquist frequency of
/// the step, a duration too short for its lowest frequency, an unknown or dependent joint, an
/// unknown frame; sim::DivergenceError when the loop is unstable.
Result run(const Model& model, const Options& options);

/// Only the linearisation and the modes (`klimt response --modes`): no simulation. Without a
/// joint or TCP in the options, the first independent joint is the input and the output.
Result analyse(const Model& model, const Options& options);

/// Makes an independent scalar joint of a compiled model elastic (or changes its spring), as
/// `elastic:` in its file would: "what does a gearbox of this stiffness cost". Throws klimt::Error
/// for an unknown, dependent or floating joint and for a non-positive stiffness or motor inertia.
void make_elastic(Model& model, const std::string& joint, const Elastic& elastic);

/// The model with the payload of `options` added (a point mass at its frame).
Model with_payload(const Model& model, const Options& options);

/// One operating point of a sweep and its modes.
struct SweepPoint {
  Eigen::VectorXd q0;
  double payload = 0;
  std::vector<Mode> modes;
};
/// The modes over a list of poses (each a q0) or of payload masses: one of the two lists has
/// one entry, the other any number.
std::vector<SweepPoint> sweep(const Model& model, const Options& options, const std::vector<Eigen::VectorXd>& poses,
                              const std::vector<double>& payloads);

/// A scene as the subject of a response test: its assembled model with the objects its program
/// attaches before its first motion added as payloads at the TCPs that hold them (mass, centre
/// and box inertia), and its start pose, controller, gains, step, gravity and joint damping as
/// the options' defaults. Throws klimt::Error as assemble() does.
struct SceneSubject {
  Model model;
  Options options;
  std::vector<std::string> payloads;  ///< "OBJECT (MASS kg) at FRAME"
};
SceneSubject scene_subject(const Scene& scene, const LoadOptions& load = {});

/// response.json (see README: dynamic response testing).
std::string to_json(const Result& result, const std::vector<SweepPoint>& sweep = {});
/// response.csv: t, u, y (and the TCP's x, y, z; the unshaped output when shaped).
std::string to_csv(const Result& result);
/// Writes response.json, response.csv and the plots (bode.png, time_response.png, and
/// modes_sweep.png for a sweep; shaped_input.csv, a joint position input `klimt simulate
/// --position-input` reads, when shaped) into `dir` (created). Returns the file names.
std::vector<std::string> write_outputs(const Result& result, const std::string& dir,
                                       const std::vector<SweepPoint>& sweep = {});

}  // namespace klimt::response
