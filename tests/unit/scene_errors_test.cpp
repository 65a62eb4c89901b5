// Every error message of the scene reader (src/io/scene_yaml.cpp) and of the program reader
// (src/io/program_yaml.cpp, src/io/yaml_util.cpp, reached through scene program entries and
// through standalone program files), one row each: the input, a fragment of the message, and
// the line it must name. Every message is one line that starts with the file and that line.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "klimt/io.hpp"
#include "klimt/scene.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

// Inline scenes are read as if they were in scenes/, so that relative paths resolve as the
// shipped scenes' do; the file is never written.
const char* const kSource = "inline_errors.yaml";
std::string source() { return test::source_path(std::string("scenes/") + kSource); }

// Two robots, the hand mounted on the arm: lines 1 to 4. Rows that add to it start at line 5.
const std::string kHead =
    "name: t\n"
    "robots:\n"
    "  - {name: arm, model: ../assets/robots/industrial6.yaml}\n"
    "  - {name: hand, model: ../assets/grippers/four_finger.yaml, mount: {on: arm, at: RTCP}}\n";
// A robot whose closures' entries start at line 6.
const std::string kClosure = "name: t\nrobots:\n  - name: arm\n    model: x.yaml\n    closures:\n";
// One free box (line 6) after the head, for program entries that hold objects (from line 8).
const std::string kWithBox = kHead + "objects:\n  - {name: b, box: [0.1, 0.1, 0.1]}\n";

struct Row {
  std::string text;
  std::string fragment;
  int line;  // the line the message names; 0: only the file
};

// What reading `text` throws, or "" when it reads.
template <class F>
std::string message_of(F&& read) {
  try {
    read();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void expect_row(const Row& row, const std::string& message, const std::string& file) {
  SCOPED_TRACE(row.text);
  ASSERT_FALSE(message.empty()) << "no error; expected '" << row.fragment << "'";
  EXPECT_NE(message.find(row.fragment), std::string::npos) << "'" << row.fragment << "' not in: " << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << "more than one line: " << message;
  const std::string located = row.line > 0 ? file + ":" + std::to_string(row.line) + ":" : file;
  EXPECT_NE(message.find(located), std::string::npos) << "'" << located << "' not in: " << message;
}

TEST(SceneErrors, EveryMessageNamesItsLine) {
  const std::vector<Row> rows = {
      // The document and its sections.
      {"- a\n- b\n", "a scene is a map", 1},
      {"name: a/b\nrobots: []\n", "cannot name a folder", 1},
      {"name: t\n", "a scene needs 'robots'", 1},
      {"name: t\nrobots: []\n", "a scene needs 'robots'", 2},
      {kHead + "objects: {a: 1}\n", "'objects' must be a list", 5},
      {kHead + "program: {a: 1}\n", "'program' must be a list", 5},
      {kHead + "extra: 1\n", "unknown key 'extra'", 5},
      // Robots.
      {"robots:\n  - 5\n", "robot: expected a map", 2},
      {"robots:\n  - {name: arm, modle: x.yaml}\n", "unknown key 'modle'", 2},
      {"robots:\n  - {model: x.yaml}\n", "robot: needs a 'name'", 2},
      {"robots:\n  - {name: [1], model: x.yaml}\n", "robot name must be a (non-empty) text", 2},
      {"robots:\n  - {name: a/b, model: x.yaml}\n", "must not contain '/' or '.'", 2},
      {"robots:\n  - {name: arm}\n", "robot 'arm': needs 'model'", 2},
      {"robots:\n  - {name: arm, model: \"${KLIMT_NO_SUCH_VARIABLE\"}\n", "'${' without a closing '}'", 2},
      {"robots:\n  - {name: arm, model: \"${KLIMT_NO_SUCH_VARIABLE}/x.yaml\"}\n", "${KLIMT_NO_SUCH_VARIABLE} is not set", 2},
      {"robots:\n  - {name: arm, model: x.yaml, base: {xyz: [0, 0, 0]}, mount: {on: b}}\n", "not both", 2},
      {"robots:\n  - {name: arm, model: x.yaml, base: 5}\n", "robot 'arm': base must be a map {xyz, rpy}", 2},
      {"robots:\n  - {name: arm, model: x.yaml, base: {xyz: [0, 0, 0], rot: 1}}\n", "unknown key 'rot'", 2},
      {"robots:\n  - {name: arm, model: x.yaml, base: {xyz: [0, 0]}}\n", "must be a list of 3 numbers", 2},
      {"robots:\n  - {name: arm, model: x.yaml, base: {xyz: [0, zero, 0]}}\n", "is 'zero'", 2},
      {"robots:\n  - {name: arm, model: x.yaml, base: {xyz: [0, [1], 0]}}\n", "must be a number", 2},
      {"robots:\n  - {name: arm, model: x.yaml, base: {xyz: [0, .nan, 0]}}\n", "base xyz is '.nan' (expected a finite number)", 2},
      {"robots:\n  - {name: arm, model: x.yaml, initial: 5}\n", "initial must be a list of joint values", 2},
      {"robots:\n  - {name: a, model: x.yaml}\n  - {name: b, model: y.yaml, mount: {at: RTCP}}\n", "mount needs 'on'", 3},
      {"robots:\n  - {name: arm, model: x.yaml, tcp: {name: t}}\n", "tcp is a frame name, or {name, link", 2},
      {"robots:\n  - {name: a, model: x.yaml}\n  - {name: a, model: y.yaml, mount: {on: a}}\n", "a second robot with this name", 3},
      {"robots:\n  - {name: a, model: x.yaml}\n  - {name: b, model: y.yaml}\nprogram:\n  - parallel: [{ptp: {robot: a, to: [0]}}]\n",
       "parallel: a list of at least two motions", 5},
      {"robots:\n  - {name: a, model: x.yaml}\n  - {name: b, model: y.yaml}\nprogram:\n  - parallel:\n"
       "      - ptp: {robot: a, to: [0]}\n      - ptp: {robot: a, to: [1]}\n",
       "program entry 2 (ptp): robot 'a' has a motion already in this parallel block", 7},
      {"robots:\n  - {name: a, model: x.yaml}\n  - {name: b, model: y.yaml}\nprogram:\n  - parallel:\n"
       "      - ptp: {robot: a, to: [0]}\n      - wait: 1\n",
       "program entry 2 (wait): a parallel block holds ptp, lin, circ and grip motions only", 7},
      {"robots:\n  - {name: a, model: x.yaml, mount: {on: b}}\n  - {name: b, model: y.yaml, mount: {on: a}}\n",
       "every robot is mounted on another", 2},
      {"robots:\n  - {name: a, model: x.yaml}\n  - {name: b, model: y.yaml, mount: {on: b}}\n", "robot 'b': mounted on itself", 3},
      {"robots:\n  - {name: a, model: x.yaml}\n  - {name: b, model: y.yaml, mount: {on: c}}\n",
       "mounted on 'c', which is not a robot of the scene", 3},
      {"robots:\n  - {name: a, model: x.yaml}\n  - {name: b, model: y.yaml, mount: {on: c}}\n"
       "  - {name: c, model: z.yaml, mount: {on: b}}\n",
       "the mounts form a cycle", 3},
      // Loop closures of a robot (the links are checked when the robot is loaded: stages_test).
      {"robots:\n  - {name: arm, model: x.yaml, closures: 5}\n", "robot 'arm': closures: a list of {a: LINK, a_pivot", 2},
      {"robots:\n  - {name: arm, model: x.yaml, closures: []}\n", "robot 'arm': closures: a list of", 2},
      {kClosure + "      - 7\n", "robot 'arm': closure 1: expected a map", 6},
      {kClosure + "      - {a: l1, a_pivot: [0, .nan, 0], b: l2, b_pivot: [0, 0, 0]}\n",
       "robot 'arm': closure 1: a_pivot is '.nan' (expected a finite number)", 6},
      {kClosure + "      - {a: l1, a_pivot: [0, 0, 0], b: l2, b_pivot: [0, 0, .inf]}\n",
       "robot 'arm': closure 1: b_pivot is '.inf' (expected a finite number)", 6},
      {kClosure + "      - {a: l1, a_pivot: [0, 0], b: l2, b_pivot: [0, 0, 0]}\n", "closure 1: a_pivot must be a list of 3 numbers", 6},
      {kClosure + "      - {a: l1, a_pivot: 0.2, b: l2, b_pivot: [0, 0, 0]}\n", "closure 1: a_pivot must be a list of 3 numbers", 6},
      {kClosure + "      - {a: l1, a_pivot: [0, x, 0], b: l2, b_pivot: [0, 0, 0]}\n", "closure 1: a_pivot is 'x'", 6},
      {kClosure + "      - {a: l1, a_pivot: [0, 0, 0], b: l2}\n", "robot 'arm': closure 1: needs 'b_pivot'", 6},
      {kClosure + "      - {a: l1, a_pivot: [0, 0, 0], b: l2, b_pivot: [0, 0, 0], c: l3}\n", "closure 1: unknown key 'c'", 6},
      {kClosure + "      - {a: [l1], a_pivot: [0, 0, 0], b: l2, b_pivot: [0, 0, 0]}\n", "closure 1: a must be a (non-empty) text", 6},
      {kClosure + "      - {a: l1, a_pivot: [0, 0, 0], b: l1, b_pivot: [0, 0, 0]}\n", "closure 1: a and b are both link 'l1'", 6},
      {kClosure + "      - {a: l1, a_pivot: [0, 0, 0], b: l2, b_pivot: [0, 0, 0]}\n      - {a: l1, a_pivot: [0, 0, 0], b: l2, b_pivot: [1]}\n",
       "robot 'arm': closure 2: b_pivot must be a list of 3 numbers", 7},
      // Objects.
      {kHead + "objects:\n  - {box: [1, 1, 1]}\n", "object: needs a 'name'", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 0, 1]}\n", "box sizes must be positive", 6},
      {kHead + "objects:\n  - {name: b, cylinder: {radius: 0.1}}\n", "needs radius and length", 6},
      {kHead + "objects:\n  - {name: b, sphere: {diameter: 0.1}}\n", "unknown key 'diameter'", 6},
      {kHead + "objects:\n  - {name: b, sphere: -0.1}\n", "radius must be positive, not -0.1", 6},
      {kHead + "objects:\n  - {name: b, mesh: no_such_mesh.stl}\n", "does not exist", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], scale: [2, 2, 2]}\n", "'scale' is for meshes", 6},
      {kHead + "objects:\n  - {name: b, mass: 1}\n", "needs exactly one shape", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], sphere: 1}\n", "needs exactly one shape", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], mass: -1}\n", "mass must not be negative, not -1", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], restitution: 1.5}\n", "restitution must lie in [0, 1]", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], color: [1, 0]}\n", "color is [r, g, b]", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], color: [1, 0, 2]}\n", "color values lie in 0..1", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], place: {tolerance: 0.1}}\n", "place needs 'xyz'", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], place: {xyz: [0, 0, 0], tolerance: 0}}\n",
       "place tolerance must be positive", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], mass: 0, place: [1, 0, 0]}\n", "has no place to reach", 6},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1]}\n  - {name: b, sphere: 1}\n", "a second object with this name", 7},
      {kHead + "objects:\n  - {name: b, box: [1, 1, 1], pose: {xyz: [0, 0, 0], relative_to: leg}}\n",
       "pose relative to 'leg', which is not a robot of the scene", 6},
      // Simulation.
      {kHead + "simulation: {dt: 0}\n", "simulation dt must be positive, not 0", 5},
      {kHead + "simulation: {dt: 0.05}\n", "is too coarse (at most 0.01 s)", 5},
      {kHead + "simulation: {controller: magic}\n", "magic", 5},
      {kHead + "simulation: {solver_iterations: 2.5}\n", "whole number up to 10000", 5},
      {kHead + "simulation: {self_collision: maybe}\n", "must be true or false", 5},
      {kHead + "simulation: {self_collision_ignore: [a, b]}\n", "each entry is a pair of link names", 5},
      {kHead + "simulation: {self_collision_ignore: {a: b}}\n", "a list of link pairs", 5},
      {kHead + "simulation: {gains: 5}\n", "simulation gains: a list", 5},
      {kHead + "simulation:\n  gains:\n    - {robot: arm, kp: 1}\n", "gain: needs 'joint'", 7},
      {kHead + "simulation:\n  gains:\n    - {robot: arm, joint: a1}\n", "give kp, kd or both", 7},
      {kHead + "simulation:\n  gains:\n    - {robot: leg, joint: a1, kp: 1}\n", "gain: no robot named 'leg'", 7},
      {kHead + "simulation:\n  gains:\n    - {joint: a1, kp: 1}\n", "gain: needs 'robot' (the scene has 2 robots)", 7},
      // Camera and output.
      {kHead + "camera: {position: [1, 0, 0]}\n", "camera: needs 'position' and 'target'", 5},
      {kHead + "camera: {position: [1, 0, 0], target: [0, 0, 0], fov: 170}\n", "below 170", 5},
      {kHead + "camera: {position: [1, 0, 0], target: [1, 0, 0]}\n", "position and target coincide", 5},
      {kHead + "camera: {position: [0, 0, 1], target: [0, 0, 0]}\n", "parallel to the view direction", 5},
      {kHead + "output: {video: maybe}\n", "must be true or false", 5},
      {kHead + "output: {antialias: best}\n", "antialias is fxaa, none, msaa2 or msaa4", 5},
      {kHead + "output: {fps: 500}\n", "fps at most 240", 5},
      {kHead + "output: {size: [10]}\n", "output size is [width, height]", 5},
      {kHead + "output: {size: [10, 10]}\n", "from 16 to 7680 x 4320", 5},
      // Program entries of the scene.
      {kHead + "program:\n  - 5\n", "expected one of ptp:, lin:, circ:, grip:, wait:, step:, attach:, detach:", 6},
      {kHead + "program:\n  - {ptp: {robot: arm}, lin: {robot: arm}}\n", "expected one of ptp:", 6},
      {kHead + "program:\n  - jump: {robot: arm}\n", "unknown entry 'jump' (expected ptp, lin, circ, grip, wait, step, attach or detach)", 6},
      {kHead + "program:\n  - ptp: {robot: leg, to: [0]}\n", "program entry 1 (ptp): no robot named 'leg'", 6},
      {kHead + "program:\n  - ptp: {to: [0]}\n", "program entry 1 (ptp): needs 'robot' (the scene has 2 robots)", 6},
      {kWithBox + "program:\n  - attach: {object: b}\n", "(attach): needs 'object' and 'to'", 8},
      {kWithBox + "program:\n  - attach: {object: b, to: leg}\n", "(attach): no robot named 'leg'", 8},
      {kWithBox + "program:\n  - attach: {object: c, to: arm}\n", "(attach): no object named 'c'", 8},
      {kHead + "objects:\n  - {name: t, box: [1, 1, 1], mass: 0}\nprogram:\n  - attach: {object: t, to: hand}\n",
       "object 't' is static (mass 0)", 8},
      {kWithBox + "program:\n  - detach: {}\n", "(detach): needs 'object'", 8},
      {kWithBox + "program:\n  - detach: c\n", "(detach): no object named 'c'", 8},
      {kHead + "program:\n  - step: {robot: arm}\n", "(step): needs 'to'", 6},
      {kHead + "program:\n  - step: {robot: arm, to: {a2: 0.1}}\n  - ptp: {robot: arm, to: [0, 0, 0, 0, 0, 0]}\n",
       "only step, wait, attach and detach", 7},
      // Motions (the program reader, through scene entries).
      {kHead + "program:\n  - ptp: 5\n", "expected a map of settings", 6},
      {kHead + "program:\n  - ptp: {robot: arm, to: [0, 0, 0, 0, 0, 0], sped: 1}\n", "unknown key 'sped'", 6},
      {kHead + "program:\n  - ptp: {robot: arm}\n", "ptp needs 'to'", 6},
      {kHead + "program:\n  - ptp: {robot: arm, to: 5}\n", "a joint target is a list of values", 6},
      {kHead + "program:\n  - ptp: {robot: arm, to: {[a1]: 0.1}}\n", "a joint name must be a text", 6},
      {kHead + "program:\n  - ptp: {robot: arm, to: [0, 0, 0, 0, 0, 0], speed: -1}\n", "speed and accel must be positive", 6},
      {kHead + "program:\n  - ptp: {robot: arm, to: [0, 0, 0, 0, 0, 0], speed: 2}\n", "fractions of the joint limits, in (0, 1]", 6},
      {kHead + "program:\n  - lin: {robot: arm}\n", "lin needs 'to'", 6},
      {kHead + "program:\n  - lin: {robot: arm, to: 5}\n", "must be a map {xyz, rpy} or {xyz, quat_wxyz}", 6},
      {kHead + "program:\n  - lin: {robot: arm, to: {rpy: [0, 0, 0]}}\n", "needs 'xyz'", 6},
      {kHead + "program:\n  - lin: {robot: arm, to: {xyz: [1, 0, 1], rpx: [0, 0, 0]}}\n", "unknown key 'rpx'", 6},
      {kHead + "program:\n  - lin: {robot: arm, to: {xyz: [1, 0, 1], rpy: [0, 0, 0], quat_wxyz: [1, 0, 0, 0]}}\n",
       "give rpy or quat_wxyz, not both", 6},
      {kHead + "program:\n  - lin: {robot: arm, to: {xyz: [1, 0, 1], quat_wxyz: [1, 0, 0]}}\n", "quat_wxyz must be 4 numbers", 6},
      {kHead + "program:\n  - lin: {robot: arm, to: {xyz: [1, 0, 1], quat_wxyz: [1, 1, 0, 0]}}\n", "not a unit quaternion", 6},
      {kHead + "program:\n  - lin: {robot: arm, to: {xyz: [1, 0]}}\n", "must be a list of 3 numbers", 6},
      {kHead + "program:\n  - circ: {robot: arm, to: {xyz: [1, 0, 1]}}\n", "circ needs 'via'", 6},
      {kHead + "program:\n  - grip: {robot: hand}\n", "grip needs one of 'to: VALUE', 'close: VALUE' or 'open: true'", 6},
      {kHead + "program:\n  - grip: {robot: hand, close: 0.1, open: true}\n", "grip needs one of", 6},
      {kHead + "program:\n  - grip: {robot: hand, open: false}\n", "grip 'open' must be 'true'", 6},
      {kHead + "program:\n  - grip: {robot: hand, joint: [1], close: 0.1}\n", "grip 'joint' must be a joint name", 6},
      {kHead + "program:\n  - wait: {}\n", "wait needs 'time'", 6},
      {kHead + "program:\n  - wait: -1\n", "wait must not be negative", 6},
  };
  for (const Row& row : rows)
    expect_row(row, message_of([&] { read_scene_text(row.text, source()); }), kSource);
}

TEST(SceneErrors, AFileThatCannotBeReadIsNamed) {
  const std::string message = message_of([] { read_scene("no/such/scene.yaml"); });
  expect_row({"", "cannot be read", 0}, message, "no/such/scene.yaml");
}

// A standalone program file (`klimt plan MODEL PROGRAM`): a list of motions for one model.
TEST(ProgramErrors, EveryMessageNamesItsLine) {
  set_warning_handler([](const std::string&) {});
  const Model m = compile(load_robot(test::source_path("assets/robots/industrial6.yaml")));
  set_warning_handler({});
  const std::vector<Row> rows = {
      {"ptp: {to: [0, 0, 0, 0, 0, 0]}\n", "a program is a list of motions", 1},
      {"- 5\n", "expected one of ptp:, lin:, circ:, grip:, wait:", 1},
      {"- ptp: {to: [0, 0, 0, 0, 0, 0]}\n- jump: {to: [0]}\n", "unknown motion 'jump'", 2},
      {"- step: {to: {a2: 0.1}}\n", "unknown motion 'step'", 1},
      {"- ptp: {to: [0, 0, 0, 0, 0, 0], robot: arm}\n", "unknown key 'robot'", 1},
      {"- ptp: {to: [0, 0, 0, 0, 0, 0], speed: 0}\n", "speed and accel must be positive", 1},
      {"- lin: {to: {xyz: [1, 0, 1]}, blend: -0.1}\n", "blend not negative", 1},
      {"- wait: {time: -1}\n", "wait must not be negative", 1},
      {"- wait: {seconds: 1}\n", "unknown key 'seconds'", 1},
  };
  for (const Row& row : rows) expect_row(row, message_of([&] { read_program(row.text, "prog.yaml", m); }), "prog.yaml");
}

}  // namespace
}  // namespace klimt
