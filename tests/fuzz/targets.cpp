// The fuzz entry points (see targets.hpp). Shared by the libFuzzer programs and the regression
// replay of the normal build, so that a regression input runs exactly what found it.
#include "targets.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>

#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "klimt/render.hpp"
#include "klimt/scene.hpp"
#include "klimt/sweep.hpp"
#include "io/mesh_file.hpp"
#include "model/coupling.hpp"

namespace fs = std::filesystem;

namespace klimt::fuzz {
namespace {

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) std::abort();  // the harness itself failed: not a finding
}

// Meshes are not opened by the robot targets (the mesh target does that): a fuzzed path could
// name any file of the machine.
LoadOptions no_meshes() {
  LoadOptions o;
  o.check_meshes = false;
  return o;
}

void compile_and_move(const Chain& chain) {
  const Model m = compile(chain);
  Data d(m);
  fk(m, d, m.q_initial);
}

// The robot of the program target: a revolute arm joint, a prismatic lift and a two-finger
// gripper whose second finger mirrors the first.
const char* const kProgramRobot = R"(name: fuzzbot
links:
  - name: a1
    joint: {type: revolute, axis: [0, 0, 1]}
    limits: {lower: -3, upper: 3, velocity: 2, acceleration: 5, effort: 50}
    inertial: {mass: 1, com: [0, 0, 0.1], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}
    successors: [{name: lift, origin: {xyz: [0, 0, 0.3]}}]
  - name: lift
    joint: {type: prismatic, axis: [0, 0, 1]}
    limits: {lower: 0, upper: 0.4, velocity: 0.2, acceleration: 1, effort: 100}
    inertial: {mass: 0.5, com: [0, 0, 0.05], inertia: [0.001, 0.001, 0.001, 0, 0, 0]}
    successors: [{name: right, origin: {xyz: [0.2, 0, 0]}}, {name: left, origin: {xyz: [0.2, 0, 0]}},
                 {name: tool, origin: {xyz: [0.25, 0, 0.05]}}]
  - name: right
    joint: {type: prismatic, axis: [0, 1, 0]}
    limits: {lower: 0, upper: 0.04, velocity: 0.1, acceleration: 1, effort: 40}
    inertial: {mass: 0.05, com: [0, 0, 0.02], inertia: [1e-5, 1e-5, 1e-5, 0, 0, 0]}
  - name: left
    joint: {type: prismatic, axis: [0, 1, 0]}
    depends: {on: [right], fn: "-x"}
    limits: {lower: -0.04, upper: 0, velocity: 0.1, acceleration: 1, effort: 40}
    inertial: {mass: 0.05, com: [0, 0, 0.02], inertia: [1e-5, 1e-5, 1e-5, 0, 0, 0]}
end_effectors:
  - {name: tool, kind: RTCP}
bases:
  - {name: a1}
)";

const Model& program_model() {
  static const Model m = compile(read_yaml_robot(kProgramRobot, scratch() + "/fuzzbot.yaml"));
  return m;
}

// The base scene of the sweep target and the robot it uses, written once.
const std::string& sweep_dir() {
  static const std::string dir = [] {
    const std::string d = scratch() + "/sweep";
    fs::create_directories(d);
    write(d + "/fuzzbot.yaml", kProgramRobot);
    write(d + "/scene.yaml", R"(name: base
robots:
  - {name: bot, model: fuzzbot.yaml, base: {xyz: [0, 0, 0]}}
objects:
  - {name: box, box: [0.05, 0.05, 0.05], mass: 0.2, pose: {xyz: [0.25, 0, 0.025]}}
program:
  - ptp: {robot: bot, to: [0.2, 0.1, 0.01]}
  - wait: 0.1
simulation: {dt: 0.001, omega: 60}
output: {video: false, plots: false}
)");
    return d;
  }();
  return dir;
}

}  // namespace

const std::string& scratch() {
  static const std::string dir = [] {
    std::string t = (fs::temp_directory_path() / "klimt-fuzz-XXXXXX").string();
    if (!mkdtemp(t.data())) std::abort();
    static const std::string keep = t;
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(keep, ec);
    });
    return t;
  }();
  return dir;
}

void urdf(const std::string& input) {
  compile_and_move(read_urdf(input, scratch() + "/robot.urdf", no_meshes()));
}

void yaml_robot(const std::string& input) {
  compile_and_move(read_yaml_robot(input, scratch() + "/robot.yaml", no_meshes()));
}

void scene(const std::string& input) { read_scene_text(input, scratch() + "/scene.yaml"); }

void program(const std::string& input) { read_program(input, scratch() + "/program.yaml", program_model()); }

void expression(const std::string& input) {
  // Straight through the parser, with the one input of the coupling below (x, x1, right) ...
  detail::Expression e(input, {"right"}, "fuzz: fn");
  for (double x : {0.0, 0.5, -1.0, 1e300}) {
    for (int i = 0; i < e.size(); ++i) e.inputs()[i] = x + i;
    (void)e.eval();
  }
  // ... and as the coupling of a robot, which classifies it (linear or not) and evaluates it over
  // the limits.
  std::string text = kProgramRobot;
  const std::string fn = "fn: \"-x\"";
  std::string quoted;
  for (char c : input) {
    if (c == '"' || c == '\\') quoted += '\\';
    if (c == '\n') { quoted += "\\n"; continue; }
    quoted += c;
  }
  text.replace(text.find(fn), fn.size(), "fn: \"" + quoted + "\"");
  compile_and_move(read_yaml_robot(text, scratch() + "/coupled.yaml", no_meshes()));
}

void mesh(const std::string& input) {
  static const char* const kExt[] = {".stl", ".obj", ".dae", ".ply", ".off", ".gltf"};
  if (input.empty()) return;
  const std::string path = scratch() + "/mesh" + kExt[static_cast<unsigned char>(input[0]) % 6];
  write(path, input.substr(1));
  render::load_mesh(path);
  fs::remove(path);
}

void sweep(const std::string& input) { sweep::read_sweep_text(input, sweep_dir() + "/sweep.yaml", no_meshes()); }

void cad(const std::string& input) {
  static const char* const kExt[] = {".wrl", ".iv", ".xml"};
  if (input.empty()) return;
  const int kind = static_cast<unsigned char>(input[0]) % 3;
  const std::string path = scratch() + "/cad" + kExt[kind];
  write(path, input.substr(1));
  if (kind == 1) (void)io::read_mesh_file(path);
  else compile_and_move(load_robot(path, no_meshes()));
  fs::remove(path);
}

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {{"urdf", urdf},         {"yaml_robot", yaml_robot}, {"scene", scene},
                                        {"program", program},   {"expression", expression}, {"mesh", mesh},
                                        {"sweep", sweep},       {"cad", cad}};
  return t;
}

int one_input(void (*run)(const std::string&), const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] {
    set_warning_handler([](const std::string&) {});
    return true;
  }();
  (void)quiet;
  try {
    run(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const Error&) {
    // Refused with klimt's message: the expected outcome for bad input.
  }
  return 0;
}

}  // namespace klimt::fuzz
