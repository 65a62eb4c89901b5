// Physical simulation: a Model compiled into Bullet btMultiBody objects (double precision), one
// per robot, objects and a ground plane beside them, controllers that follow a planned
// trajectory, and a recording of every run.
//
// Bullet stays behind this header (no Bullet type appears here). Each tree of bodies under the
// world (a robot with what is mounted on it: the robots of a work cell are several trees of one
// Model) is a multibody of its own, with a fixed base at the world origin or, where the tree's
// root has a floating joint, that body as its free base. It has one Bullet link per body of the
// tree, in the Model's order; every link carries a collider, because
// Bullet silently ignores constraints on links without one. Dependent joints (the paper's set D)
// stay separate Bullet joints held by constraints: a linear dependency by a gear constraint, an
// expression by a coupling constraint of klimt's own, re-linearised every step. A link attached
// twice (a closed chain) becomes a point-to-point or fixed loop-closure constraint.
//
// Commands live in independent coordinates (size model.nv): a torque on an independent joint is
// applied to its Bullet joint, and the constraints carry it to the joints that depend on it,
// which is exactly the projection tau = G' tau_all of dynamics.hpp.
//
// An elastic joint (JointInfo::elastic) gets one more Bullet link, its motor: a rotor hung from
// the fixed base, so that its kinetic energy is that of its own spin (Spong's model, as in
// dynamics.hpp), with the joint's motor inertia. The spring between motor and link is an explicit
// pair of joint torques, evaluated at the start of each step; semi-implicit Euler keeps it stable
// while omega dt < 2 (the World refuses a spring stiffer than omega dt = 1 at its step). The
// actuator torque of an elastic joint drives its motor, and the controllers see the motor.
//
// The entry points check what they are given against the model (integer compares, no
// allocation): a vector of the wrong size, or an index of a body or object that does not exist,
// throws klimt::Error naming the function, the argument and both sizes, e.g.
// `World::set_torque: tau has 6 entries, the model 'panda' has nv = 8`. World, Controller and
// Simulation keep references to the Model (World) they are built on, which must outlive them.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "klimt/chain.hpp"
#include "klimt/dynamics.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "klimt/trajectory.hpp"

namespace klimt::sim {

/// How Bullet integrates the multibody's smooth dynamics.
enum class Integrator {
  /// Bullet's semi-implicit Euler: constraints and contacts act on the positions of the same
  /// step. Not energy-conserving: a passive double pendulum at 1 kHz gains 3.6% in 10 s.
  Euler,
  /// Bullet's fourth-order Runge-Kutta (btMultiBody::useRK4Integration): 4 dynamics evaluations
  /// a step, energy kept to 1e-9 over the same 10 s. For passive, free-swinging runs. Bullet
  /// falls back to Euler's position update whenever a constraint row acts, so with gear pairs,
  /// couplings, closures or limits (and no free objects) each step is a probe step (Euler, every
  /// row acting) that measures the constrained accelerations, then an RK4 step without the rows
  /// under the joint forces that give them; dependent joints are then put where their couplings
  /// say. A passive Panda with its gear-coupled fingers at their stops keeps its energy to 3e-9
  /// over 0.3 s (1.4e-3 without this). About twice the cost of a plain RK4 step.
  Rk4,
};
/// "euler", "rk4"; parse_integrator throws klimt::Error for anything else.
const char* to_string(Integrator integrator);
Integrator parse_integrator(const std::string& text);

/// Settings of a world. Bullet's own defaults (damping 0.04, joint speeds clamped at 100) are not
/// physical; every value that matters is set here explicitly.
struct WorldOptions {
  double dt = 1e-3;                          ///< s, fixed step
  Integrator integrator = Integrator::Euler;
  Eigen::Vector3d gravity = kGravity;
  bool ground = true;                        ///< a static plane z = ground_height
  /// Whether the robots' links collide with the ground. Off (scenes): a robot on a fixed base
  /// stands on it and only objects rest on it. On: an arm that swings down meets it. The links of
  /// a free robot (a floating root) always do: it stands on the ground.
  bool ground_touches_robot = false;
  double ground_height = 0;
  double ground_friction = 0.8;
  /// Collisions between the links of one robot that are neither parent nor child of each other,
  /// except the pairs that touch (closer than 1 mm) in the model's initial configuration (parts
  /// of one wrist, a gripper's base in its flange), the two bodies of a loop closure, the links
  /// of one coupled mechanism (a gripper's mimic fingers) and the pairs in
  /// self_collision_ignore; World::Stats::self_collision_ignored counts them.
  bool self_collision = true;
  /// Pairs of links (names in the model) whose collisions are left out; klimt::Error for a name
  /// that is no link of the model.
  std::vector<std::pair<std::string, std::string>> self_collision_ignore;
  /// N m s/rad (N s/m) on every joint in place of the robot file's own damping; unset: each
  /// joint's own (JointInfo::damping). Friction and armature always come from the file.
  std::optional<double> joint_damping;
  double link_friction = 1.0;                ///< friction of the robot's colliders
  double max_joint_velocity = 1e3;           ///< Bullet's clamp, rad/s (far above any real joint)
  double constraint_erp = 0.2;               ///< position correction of couplings and closures
  int solver_iterations = 100;
  /// A joint (rad/s, m/s) or object (m/s) faster than this, or any NaN, ends the run as diverged.
  double divergence_speed = 500;
  /// Mass (kg) and inertia (kg m^2) given to bodies that have none (frames merged into nothing,
  /// links without <inertial>), so that Bullet's articulated inertias stay invertible.
  double min_mass = 1e-3, min_inertia = 1e-7;
};

/// A free object in the world: a box, cylinder, sphere or convex mesh.
struct ObjectSpec {
  std::string name;
  Geometry geometry;                         ///< its origin is ignored; `pose` places it
  double mass = 0.1;                         ///< kg; 0 makes a static object (a table)
  double friction = 0.8;
  double restitution = 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< initial pose in the world
};

/// One contact point between two bodies ("link NAME", "object NAME" or "ground").
struct Contact {
  std::string body_a, body_b;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< on body B, world
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< from B towards A, world
  double normal_force = 0;                           ///< N
};

/// A run that went numerically wrong: NaN, or a body far beyond any physical speed.
class DivergenceError : public Error {
 public:
  DivergenceError(const std::string& message, long step, double time, std::string body)
      : Error(message), step(step), time(time), body(std::move(body)) {}
  long step;
  double time;
  std::string body;
};

/// A Bullet world holding one Model (one robot with its mounted grippers, or the several robots of
/// a work cell, each its own multibody), a ground plane and objects.
class World {
 public:
  /// Builds the multibodies. Throws klimt::Error for what cannot be simulated (a floating joint
  /// under another link, a floating root without mass or inertia, a coupling between two robots).
  explicit World(const Model& model, const WorldOptions& options = {});
  /// A temporary Model would be gone before the first step.
  explicit World(Model&&, const WorldOptions& = {}) = delete;
  explicit World(const Model&&, const WorldOptions& = {}) = delete;
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const Model& model() const;
  const WorldOptions& options() const;

  /// Adds an object; returns its index. Throws klimt::Error for a bad shape, mass or name.
  int add_object(const ObjectSpec& object);
  /// Objects by index (0 .. object_count() - 1; klimt::Error for any other).
  int object_count() const;
  const ObjectSpec& object(int index) const;
  int object_index(const std::string& name) const;  ///< -1 when there is none
  Eigen::Isometry3d object_pose(int index) const;
  Eigen::Vector3d object_velocity(int index) const;  ///< linear, m/s

  /// Holds `object` rigidly at its present pose relative to `frame` (a suction tool) until
  /// detach(). Throws klimt::Error when the object or the frame is invalid.
  void attach(int object, FrameId frame);
  void detach(int object);
  bool attached(int object) const;

  /// Closes a loop the robot file cannot express (URDF has no closed chains): point p_A of body
  /// a (in its body frame) is held on point p_B of body b. Returns its index among the closures.
  /// Where the two points miss each other at the present state in a direction no motion of the
  /// joints can close (a planar linkage's normal, pivots given to a few digits), that part of
  /// the offset is taken off p_B: a row that chased it would do work on the loop. Throws
  /// klimt::Error for an unknown body.
  int add_point_closure(int body_a, const Eigen::Vector3d& p_A, int body_b, const Eigen::Vector3d& p_B);

  /// Sets positions and velocities in independent coordinates; dependent joints are set from
  /// their couplings, so that every constraint starts satisfied. Sizes model.nq and model.nv.
  void set_state(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v);
  /// Motor positions and velocities of the elastic joints (size model.motors.size()). set_state
  /// puts every motor where its link is (springs relaxed); this puts them elsewhere, e.g. where
  /// the springs hold the links against gravity.
  void set_motor_state(const Eigen::Ref<const Eigen::VectorXd>& theta, const Eigen::Ref<const Eigen::VectorXd>& theta_dot);
  /// Independent joint forces (size model.nv) for the following steps; an elastic joint's goes
  /// to its motor.
  void set_torque(const Eigen::Ref<const Eigen::VectorXd>& tau);
  /// Joint forces on the links besides the actuators' (size model.nv), for the following steps:
  /// an external load. On a rigid joint it adds to set_torque's.
  void set_link_torque(const Eigen::Ref<const Eigen::VectorXd>& tau);

  /// Advances one step of options().dt. Throws DivergenceError naming the step, time and body.
  void step();
  double time() const;
  long steps() const;

  /// The state after the last step: every coordinate (model.nq_all, dependent ones as Bullet
  /// moved them), and the independent coordinates picked out of them.
  const Eigen::VectorXd& q_all() const;
  const Eigen::VectorXd& v_all() const;
  Eigen::VectorXd q() const;
  Eigen::VectorXd v() const;
  /// Motor positions and velocities of the elastic joints after the last step (model.motors).
  const Eigen::VectorXd& motor_q() const;
  const Eigen::VectorXd& motor_v() const;
  /// World pose of a body (an index into model.bodies) as Bullet has it (its Model body frame,
  /// not Bullet's inertia frame).
  Eigen::Isometry3d body_pose(int body) const;

  /// Largest |q_dependent - f(inputs)| over the couplings (rad or m) at the present state.
  double coupling_residual() const;
  /// Largest loop-closure error (m, plus rad for fixed closures) at the present state.
  double closure_residual() const;
  /// Kinetic plus potential energy of the robot and the objects (J), potential from z = 0.
  double energy() const;
  /// The robot's centre of mass (world), its linear momentum (kg m/s) and its angular momentum
  /// about the centre of mass (kg m^2/s), world axes, from Bullet's link states.
  struct Momentum {
    Eigen::Vector3d com = Eigen::Vector3d::Zero(), p = Eigen::Vector3d::Zero(), L = Eigen::Vector3d::Zero();
  };
  Momentum momentum() const;
  /// The same of some bodies (indices into model.bodies: a free robot, the bodies under its root).
  Momentum momentum(const std::vector<int>& bodies) const;
  /// Contacts of the last step with a normal force above zero (built when asked for).
  const std::vector<Contact>& contacts() const;

  /// What the multibody was built from (for tests and `klimt simulate --json`).
  struct Stats {
    int multibodies = 0;  ///< one per tree of bodies under the world (a robot)
    int links = 0, colliders = 0, gear_constraints = 0, coupling_constraints = 0,
        closure_constraints = 0, limit_constraints = 0, friction_constraints = 0;
    int motors = 0;  ///< links added for the motors of elastic joints
    /// Pairs of a robot's own links left out of self-collision: touching in the initial
    /// configuration, or listed in WorldOptions::self_collision_ignore.
    int self_collision_ignored = 0;
  };
  Stats stats() const;

  struct Impl;

 private:
  friend struct WorldAccess;  // src/sim/world_access.hpp: the Bullet objects, for benchmarks
  std::unique_ptr<Impl> impl_;
};

/// How torques are computed from the reference and the measured state.
enum class ControllerKind {
  ComputedTorque,  ///< tau = M(q) (a_ref + Kp e + Kd e') + h(q, v), klimt's own dynamics
  Pd,              ///< tau = Kp e + Kd e' (no model)
  Passive,         ///< tau = 0
};

/// "computed-torque", "pd", "passive"; parse_controller throws klimt::Error for anything else.
const char* to_string(ControllerKind kind);
ControllerKind parse_controller(const std::string& text);

struct ControllerOptions {
  ControllerKind kind = ControllerKind::ComputedTorque;
  /// Computed torque: natural frequency (rad/s) and damping ratio of the error dynamics,
  /// Kp = omega^2, Kd = 2 zeta omega, for every joint unless `kp`/`kd` are given.
  double omega = 60, zeta = 1.0;
  /// Per-joint gains (size model.nv) that replace the defaults. For PD their unit is N m/rad
  /// and N m s/rad; the default PD gains are diag(M(q0)) * omega^2 and diag(M(q0)) * 2 zeta omega
  /// (see default_gains).
  Eigen::VectorXd kp, kd;
  /// Where PD's default gains take each joint's inertia, q0 above (independent coordinates;
  /// empty: the model's initial values).
  Eigen::VectorXd q_gains;
  /// Single gains replaced after the defaults (or kp/kd): one joint, by independent velocity index.
  struct GainOverride {
    int iv = -1;
    std::optional<double> kp, kd;
    /// The most the joint's actuator gives (replaces its effort limit): a gripper's squeeze.
    std::optional<double> effort;
  };
  std::vector<GainOverride> overrides;
  /// The dynamics the controller believes in (default: the simulated model itself). A payload
  /// or a model error makes the two differ.
  const Model* model = nullptr;
  /// The gravity of the feed-forward (Simulation sets the world's).
  Eigen::Vector3d gravity = kGravity;
};

/// The gains of a controller: Kp and Kd per independent velocity.
struct Gains {
  Eigen::VectorXd kp, kd;
};

/// The default gains of `options` at configuration `q` (independent coordinates): omega^2 and
/// 2 zeta omega for computed torque (the error dynamics' units, 1/s^2 and 1/s); the same scaled by
/// each joint's own inertia diag(M(q)) for PD; options.kp/kd replace them where given, and
/// options.overrides replace single joints last. Passive gets computed torque's (unused). The one
/// source of the gains: the Controller and the scene run both call it. Throws klimt::Error for a
/// bad size, a negative or non-finite gain, or an override of a joint that does not exist.
Gains default_gains(const Model& model, const ControllerOptions& options, const Eigen::Ref<const Eigen::VectorXd>& q);

/// A feedback controller in independent coordinates. Saturates at each joint's effort limit.
/// For an elastic joint it measures and drives the motor: q and v carry the motor's position and
/// velocity there, and computed torque adds the motor inertia times the commanded acceleration.
class Controller {
 public:
  Controller(const Model& model, const ControllerOptions& options);
  /// A temporary Model would be gone before the first compute().
  Controller(Model&&, const ControllerOptions&) = delete;
  Controller(const Model&&, const ControllerOptions&) = delete;
  ~Controller();
  Controller(Controller&&) noexcept;
  /// Writes tau (size nv) for reference (q_ref, v_ref, a_ref) at state (q, v); marks in
  /// `saturated` (size nv, 0 or 1) the joints whose torque was cut at the effort limit.
  /// Positions have model.nq entries, the other vectors model.nv. No allocation.
  void compute(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
               const Eigen::Ref<const Eigen::VectorXd>& q_ref, const Eigen::Ref<const Eigen::VectorXd>& v_ref,
               const Eigen::Ref<const Eigen::VectorXd>& a_ref, Eigen::Ref<Eigen::VectorXd> tau,
               Eigen::Ref<Eigen::VectorXi> saturated);
  const ControllerOptions& options() const;
  const Eigen::VectorXd& kp() const;
  const Eigen::VectorXd& kd() const;
  /// Where compute() saturates each joint: its effort limit, or an override's effort.
  const Eigen::VectorXd& effort() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Everything a run records, at a chosen rate. Joint columns cover every movable joint of the
/// model (dependent ones included), in model.joints order; the reference of a dependent joint
/// is its coupling applied to the reference of its inputs.
struct Recording {
  std::vector<std::string> joints;    ///< names, every joint of the model in its order
  std::vector<double> t;              ///< s
  /// One vector (size joints) per sample; a floating root's entries are 0 (its pose is in `bases`).
  std::vector<Eigen::VectorXd> q, qd, tau, qref;
  /// A free robot: one floating root of the model and what it carries.
  struct Base {
    int joint = -1;  ///< the floating root's index in `joints`
    /// Its columns are LABEL.base.x ... LABEL.L.z; empty: base.x ... L.z. The simulation gives
    /// the floating joint's name when the model has several floating roots, nothing for one.
    std::string label;
    /// Per sample: the root's pose, x y z qw qx qy qz (world), and of the links under it the
    /// centre of mass, the linear momentum and the angular momentum about the centre of mass
    /// (World::momentum).
    std::vector<Eigen::Matrix<double, 7, 1>> pose;
    std::vector<Eigen::Vector3d> com, p, L;
  };
  std::vector<Base> bases;  ///< one per floating root, in model.joints order; empty: none
  /// Whether joint i (an index into `joints`) is a floating root (its columns are its base's).
  bool is_base(std::size_t i) const;
  /// Elastic joints: their names (model.motors order) and the motor positions at each sample.
  std::vector<std::string> motors;
  std::vector<Eigen::VectorXd> q_motor;
  std::vector<double> energy;         ///< J
  std::vector<double> coupling_residual, closure_residual;
  /// Contacts at each sample (the full list only at recorded samples).
  std::vector<std::vector<Contact>> contacts;
  struct Saturation {
    double t = 0;
    std::string joint;
    double tau_wanted = 0, limit = 0;
  };
  /// Every step where a joint's torque was cut (not only recorded samples), merged into one
  /// event per joint while it stays saturated.
  std::vector<Saturation> saturations;

  /// CSV: t, q.NAME..., qd.NAME..., tau.NAME..., qref.NAME... (every joint but a floating root),
  /// energy, qm.NAME... for the motors of elastic joints, and for each floating root base.x base.y base.z base.qw
  /// base.qx base.qy base.qz com.x com.y com.z p.x p.y p.z L.x L.y L.z (each after LABEL. where it has a label).
  std::string csv() const;
};

/// Figures of a run.
struct Summary {
  double duration = 0;   ///< simulated s
  long steps = 0;
  double wall_time = 0;  ///< s
  std::vector<std::string> joints;  ///< every joint but a floating root
  std::vector<double> max_tracking_error, max_torque, rms_torque, effort_limit;  ///< per joint
  int saturations = 0;
  double max_coupling_residual = 0, max_closure_residual = 0;
  long contact_samples = 0;  ///< recorded samples with at least one contact
  double energy_start = 0, energy_end = 0, max_energy_drift = 0;  ///< J; drift relative
};

struct SimulationOptions {
  double record_rate = 100;   ///< Hz; 0 records every step
  ControllerOptions controller;
  bool record_contacts = true;
};

/// Time-stamped joint input: torques (applied as they are) or positions (followed by the
/// controller, velocities and accelerations by differences), linearly interpolated.
struct JointInput {
  enum class Kind { Torque, Position };
  Kind kind = Kind::Position;
  std::vector<double> t;
  std::vector<Eigen::VectorXd> values;  ///< size model.nv each
};
/// Reads a CSV with a header `t,NAME,...` (independent joints by name; those not given hold
/// their initial value or get no torque). Throws klimt::Error naming the file, line and column.
JointInput read_joint_input(const std::string& text, const std::string& source, const Model& model,
                            JointInput::Kind kind);

/// Steps a world along a reference with a controller, and records.
class Simulation {
 public:
  /// Keeps a reference to `world` (and so to its Model), which must outlive the simulation.
  Simulation(World& world, const SimulationOptions& options);
  ~Simulation();
  /// The reference: a planned trajectory (held at its end once it is over), a joint input, or
  /// none (hold the present pose; with ControllerKind::Passive nothing is applied). Both are
  /// kept by pointer and must outlive the run. Throws klimt::Error for a trajectory or input of
  /// another size than the model's.
  void follow(const Trajectory* trajectory);
  void follow(const JointInput* input);
  /// A reference computed from time: fills q (nq), v and a (nv) for time t (excitation
  /// signals). Called once a step; it must not allocate.
  using ReferenceFunction = std::function<void(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                                               Eigen::Ref<Eigen::VectorXd> a)>;
  void follow(const ReferenceFunction* reference);
  /// External joint forces, every step: `actuator` (nv) is added to the controller's torques
  /// after their saturation (a disturbance of the drive: on the motor of an elastic joint),
  /// `link` (nv) acts on the links (a load, e.g. J' F of a force at the TCP). Both are zero when
  /// it is called, with the time and the link state (q: nq, v: nv). Kept by pointer (null:
  /// none); it must not allocate.
  using ExternalForce = std::function<void(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                           Eigen::Ref<Eigen::VectorXd> actuator, Eigen::Ref<Eigen::VectorXd> link)>;
  void set_external_force(const ExternalForce* force);
  /// One control step and one world step. Throws DivergenceError.
  void step();
  /// Steps until `duration` seconds of simulated time have passed since construction.
  void run_until(double time);
  World& world();
  const Recording& recording() const;
  Summary summary() const;
  /// The reference of the last step, independent coordinates.
  const Eigen::VectorXd& q_ref() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace klimt::sim
