// Scene runs: the main job. A scene file names robots and grippers (mounted on each other into
// one multibody), objects, a program for the robots, the simulation, a camera and the outputs;
// a run assembles, plans, simulates, records and renders it, and writes a video, plots, a CSV
// and a report.
//
//   Scene scene = read_scene("scenes/demo.yaml");      // the file, checked strictly
//   Assembly assembly = assemble(scene);              // load, mount, compile
//   ScenePlan plan = plan_scene(scene, assembly);     // the program planned and checked
//   RunResult result = run_scene(scene, {});          // all of it, outputs in out/demo/
//
// Every stage throws klimt::Error naming the scene file, the entry and the reason; run_scene
// writes its outputs into a temporary folder and moves it into place at the end, so a failed run
// leaves nothing half-written.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "klimt/sim.hpp"
#include "klimt/trajectory.hpp"

namespace klimt {

// ---- The scene file ---------------------------------------------------------------------------

/// A point-to-point loop closure on a robot's links (`closures:` of a scene robot): the closed
/// loops its file cannot express (URDF has no closed chains; minitaur's five-bar legs). Point
/// `a_pivot` of link `a` is held on point `b_pivot` of link `b` by a constraint of the simulation.
/// Links are named as in the robot's own file; each pivot is in its own link's frame: the frame
/// the link's joint moves (a URDF `<link>`'s frame, the child frame of its `<joint>`), NOT its
/// inertial (centre-of-mass) frame as pybullet's createConstraint takes it. The two coincide
/// where the link's `<inertial>` has no `<origin>`.
struct SceneClosure {
  std::string a, b;
  Eigen::Vector3d a_pivot = Eigen::Vector3d::Zero(), b_pivot = Eigen::Vector3d::Zero();
  std::string where;  ///< "scene.yaml:LINE: robot 'NAME': closure N"
};

/// A robot or gripper of the scene.
struct SceneRobot {
  std::string name;
  std::string model;  ///< as the file writes it
  std::string path;   ///< ${VARIABLES} expanded, relative to the scene file's folder
  /// The robot that is not mounted: the world pose of its bases. A mounted robot: an offset
  /// between the mount frame and its bases.
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  std::string mount_on;            ///< the host robot; empty: not mounted
  std::string mount_at = "RTCP";   ///< a frame of the host ("RTCP": the host's first free RTCP)
  /// TCP of this robot (Cartesian targets, attach): a frame of its own; empty: automatic (see
  /// README). With `tcp_link` set, a VTCP named `tcp` is added on that link at `tcp_offset`.
  std::string tcp, tcp_link;
  Eigen::Isometry3d tcp_offset = Eigen::Isometry3d::Identity();
  /// Start configuration of its independent joints (empty: the robot file's values).
  std::vector<MotionSpec::JointValue> initial;
  bool initial_in_order = false;
  /// A free robot (legged, mobile): its root link gets a floating joint (klimt::free_root) that
  /// starts at the robot's base pose, and the robot's links touch the ground.
  bool floating = false;
  /// `collision: {decompose: auto | hull}`: how its meshes become colliders, in place of the
  /// robot file's own setting (unset: the file's, by default auto).
  std::optional<MeshCollider> collider;
  /// Loop closures on its links, added to the simulated world (the plan and the controller do
  /// not know them: joints they drive, such as minitaur's knees, are best left passive).
  std::vector<SceneClosure> closures;
  std::string where;  ///< "scene.yaml:LINE: robot 'NAME'"
};

/// A free or static object.
struct SceneObject {
  sim::ObjectSpec spec;  ///< name, shape, mass (0: static, e.g. a table), friction, pose
  Eigen::Vector4d color{0.8, 0.3, 0.2, 1.0};
  /// The pose is relative to this robot's TCP at the start configuration; empty: the world.
  std::string relative_to;
  /// Where the object is expected to end (its centre); when absent, where the program carries
  /// it (see README: grasp success).
  std::optional<Eigen::Vector3d> place;
  double place_tolerance = 0.01;  ///< m
  std::string where;
};

/// One entry of the program.
struct SceneStep {
  enum class Kind {
    Motion,  ///< ptp, lin, circ, grip, wait
    Step,    ///< a joint-space step of the reference, held for spec.motion.wait seconds
    Attach,  ///< suction: `object` held rigidly at the TCP of `robot`
    Detach,  ///< suction released
  };
  Kind kind = Kind::Motion;
  std::string label;  ///< "scene.yaml:LINE: program entry N (KIND)"
  std::string robot;  ///< the robot it commands (empty for wait, detach)
  MotionSpec spec;    ///< Motion; Step: spec.joints are the targets
  std::string object;  ///< Attach, Detach
  /// A motion after the first of a `parallel:` block: it starts with the motion before it.
  bool with_previous = false;
};

struct SceneSimulation {
  sim::WorldOptions world;
  sim::ControllerKind controller = sim::ControllerKind::ComputedTorque;
  double omega = 60, zeta = 1.0;  ///< computed torque's error dynamics (see sim.hpp)
  /// Per-joint gains (joint names of the assembly, or ROBOT.JOINT), replacing the defaults.
  struct Gain {
    std::string robot, joint;
    std::optional<double> kp, kd;
    std::string where;
  };
  std::vector<Gain> gains;
  /// Where `self_collision_ignore` (world.self_collision_ignore: link names of the assembly) is
  /// written, for the message naming a link that is not there.
  std::string self_collision_ignore_where;
  double settle = 0.5;        ///< s simulated after the program ends
  double record_rate = 100;   ///< Hz of trajectory.csv, the plots and the metrics; 0: every step
};

struct SceneCamera {
  bool given = false;  ///< false: framed automatically around the scene at the start
  Eigen::Vector3d position{1.5, 1.2, 1.0}, target{0.3, 0, 0.3}, up = Eigen::Vector3d::UnitZ();
  double fov_deg = 40;
};

struct SceneOutput {
  bool video = true;
  double fps = 30;
  int width = 1280, height = 720;
  bool plots = true;
  bool gif = false;    ///< video.gif as well
  bool frames = false; ///< frames/frame_NNNNN.png as well
  /// keyframes/NN.png: 4-6 small pictures (320x240) at the start, at every grasp's close and
  /// open, and at the end; written with or without the video (they take a fraction of a second).
  bool keyframes = true;
  /// replay.glb: the run as an animated glTF 2.0 binary (a node per body and object, 30 Hz).
  bool replay = true;
  /// Picture quality against speed (llvmpipe renders on the CPU): "fxaa" (the renderer's
  /// default post pass), "none", "msaa2" or "msaa4"; and sun shadows.
  std::string antialias = "fxaa";
  bool shadows = true;
};

struct Scene {
  std::string name;    ///< `name:`, else the file's stem; the output folder is out/NAME
  std::string source;  ///< the file, for messages
  std::vector<SceneRobot> robots;
  std::vector<SceneObject> objects;
  std::vector<SceneStep> program;
  SceneSimulation simulation;
  SceneCamera camera;
  SceneOutput output;

  const SceneRobot* find_robot(const std::string& name) const;
  int object_index(const std::string& name) const;  ///< -1 when there is none
};

/// Reads and checks a scene file (unknown keys, missing fields, bad values, names of robots and
/// objects that do not exist). Model files are not loaded yet. Throws klimt::Error
/// "FILE:LINE: ENTRY: REASON".
Scene read_scene(const std::string& path);
/// The same from text; `source` names the file in messages and anchors relative paths.
Scene read_scene_text(const std::string& text, const std::string& source);

/// Expands ${NAME} in a model path from the environment; ${KLIMT_SHARED_ROBOTS} defaults to the
/// first shared/robots folder found beside the scene file or a folder above it. Throws
/// klimt::Error naming `where` for an unset variable.
std::string expand_path_variables(const std::string& text, const std::string& scene_dir, const std::string& where);

// ---- Assembly -------------------------------------------------------------------------------

/// A robot of the scene inside the assembly.
struct AssembledRobot {
  std::string name;
  JointScope scope;         ///< its independent joints in the assembly, by its own names, in its order
  std::vector<int> joints;  ///< every movable joint of it (Model::joints indices) but a floating root
  int floating = -1;        ///< a free robot: its floating root (Model::joints index); -1: fixed
  FrameId tcp;              ///< its TCP in the assembly (invalid when it has none)
  std::string tcp_name;     ///< the TCP's name in the assembly
  std::string host;         ///< the robot it is mounted on; empty: the root
  std::string where;
};

/// A scene closure (SceneClosure) in the assembly: bodies of the Model, pivots in their body
/// frames.
struct AssembledClosure {
  int body_a = -1, body_b = -1;
  Eigen::Vector3d p_A = Eigen::Vector3d::Zero(), p_B = Eigen::Vector3d::Zero();
  std::string where;
};

/// The robots loaded, mounted into one chain and compiled.
struct Assembly {
  Chain chain;
  Model model;
  std::vector<AssembledRobot> robots;  ///< in scene order
  Eigen::VectorXd q_start;             ///< independent coordinates at the start
  /// Each joint's name in a run's CSV columns, plots and report (Model::joints order): in a
  /// scene of several robots ROBOT.JOINT, the scene's robot name and the joint's name in the
  /// robot's own file (`arm1.a1`, `arm2.a1`, `gripper.finger_joint`); with one robot, its own
  /// name.
  std::vector<std::string> joint_labels;
  /// Every robot's `closures:`, in scene order; the pivots meet within 1 mm at q_start.
  std::vector<AssembledClosure> closures;
  const AssembledRobot* find(const std::string& name) const;
};

/// Loads every robot, mounts each on its host (only on an RTCP: the paper mounts nothing on a
/// VTCP), compiles the result. One scene is one multibody: exactly one robot is not mounted.
Assembly assemble(const Scene& scene, const LoadOptions& options = {});

// ---- The planned program ------------------------------------------------------------------

struct ScenePlan {
  /// The reference: a planned trajectory (programs of motions) or a piecewise-constant joint
  /// input (programs of steps).
  bool has_trajectory = true;
  Trajectory trajectory;
  sim::JointInput input;
  double duration = 0;  ///< of the program, without settling
  Eigen::VectorXd q_start;

  struct Entry {
    std::string label, kind, robot;
    double start = 0, duration = 0;
  };
  std::vector<Entry> entries;  ///< one per program entry, in order

  /// Attach and detach events, in time order.
  struct Event {
    double t = 0;
    bool attach = true;
    int object = -1;
    FrameId frame;  ///< attach: the TCP
    int entry = -1;
  };
  std::vector<Event> events;

  /// Steps of the reference (step-response metrics).
  struct Step {
    int entry = -1;
    double t = 0, hold = 0;
    std::vector<int> iq;          ///< independent coordinates that step
    std::vector<double> from, to;  ///< their values before and after
  };
  std::vector<Step> steps;

  /// Grasps the program makes (grip close or attach near an object, until open or detach), and
  /// where they carry the object (the object's start pose moved with the planned TCP).
  struct Grasp {
    int object = -1;
    std::string robot;
    int entry_close = -1, entry_open = -1;
    double t_close = 0, t_open = -1;
    Eigen::Vector3d expected = Eigen::Vector3d::Zero();
  };
  std::vector<Grasp> grasps;

  /// The reference at time t (independent coordinates; velocities and accelerations).
  void sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v, Eigen::Ref<Eigen::VectorXd> a) const;
};

/// Plans the program on the assembly, places relative objects, and checks the plan: every
/// target reachable and inside the limits, and no moving link running into a static object or
/// the ground (primitive and mesh bounding boxes, 5 mm tolerance). Throws klimt::Error naming
/// the scene file, the entry and the reason.
ScenePlan plan_scene(const Scene& scene, const Assembly& assembly);

/// World poses of the objects at the start (relative ones resolved against the start pose).
std::vector<Eigen::Isometry3d> object_start_poses(const Scene& scene, const Assembly& assembly);

// ---- The run --------------------------------------------------------------------------------

struct RunProgress {
  double sim_time = 0, total_time = 0;  ///< simulated seconds so far and in all
  double wall_time = 0;                 ///< seconds since the run started
  int frames = 0;                       ///< video frames rendered
};

struct RunOptions {
  std::string output_dir;  ///< empty: out/SCENE_NAME
  // Overrides of the scene's `output:` (unset: the scene's).
  std::optional<bool> video, plots, gif, frames, keyframes, replay;
  std::optional<int> width, height;
  std::optional<double> fps;
  LoadOptions load;
  /// Called from the run's thread about ten times per second of wall time.
  std::function<void(const RunProgress&)> progress;
  /// Asked between the stages and after every simulation step: a non-empty answer stops the run
  /// there with klimt::Error(SCENE: answer). The output folder is then left as it was (the
  /// temporary one removed, the rendering and encoding threads joined). `klimt run` answers for
  /// SIGINT/SIGTERM, --timeout and --max-memory.
  std::function<std::string()> stop;
};

struct RunResult {
  std::string output_dir;
  std::string report_json;  ///< the text of report.json
  double duration = 0;      ///< simulated s
  double wall_time = 0;     ///< s, the whole run with rendering and encoding
  double real_time_factor = 0;
  int video_frames = 0;
  std::vector<std::string> files;  ///< written, relative to output_dir
};

/// Assembles, plans, simulates, renders and reports a scene. A run that diverges stops with an
/// error naming the step, the time, the program entry and the body. Throws klimt::Error; nothing
/// is left in the output folder then.
RunResult run_scene(const Scene& scene, const RunOptions& options = {});

}  // namespace klimt
