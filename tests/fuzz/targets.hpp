// The entry points of the fuzz targets (tests/fuzz/fuzz_*.cpp) and of the regression replay
// (tests/unit/fuzz_replay_test.cpp): each feeds one input to a reader the way a user's file would
// reach it. They return normally or throw klimt::Error; anything else (another exception, a
// crash, a sanitizer report, a hang) is a defect.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace klimt::fuzz {

/// URDF text -> read_urdf -> compile -> FK at the initial values.
void urdf(const std::string& input);
/// klimt YAML robot text -> read_yaml_robot -> compile -> FK.
void yaml_robot(const std::string& input);
/// Scene YAML text -> read_scene_text.
void scene(const std::string& input);
/// Program YAML text -> read_program for a small fixed robot (revolute, prismatic, a gripper
/// joint with a coupling).
void program(const std::string& input);
/// A coupling expression: its text through the expression parser, then evaluated at a few
/// points; also as the `fn` of a dependent joint in a robot compiled and moved through FK.
void expression(const std::string& input);
/// Mesh bytes: the first byte picks the extension (.stl, .obj, .dae, .ply, .off, .gltf), the rest
/// is the file, loaded by the project's mesh loader (render::load_mesh).
void mesh(const std::string& input);
/// Sweep YAML text over a small base scene (written once to a temporary folder): read_sweep_text,
/// which reads the scene and builds and checks every variant.
void sweep(const std::string& input);
/// CAD bytes (issue 12's readers): the first byte picks the kind, the rest is the file. .wrl
/// (OpenHRP/Choreonoid VRML97) and .xml (OpenRAVE or GraspIt robot XML) are loaded as robots
/// (load_robot, meshes not opened) and compiled and moved; .iv (Inventor) goes through the
/// scene-graph reader as a mesh file (io::read_mesh_file).
void cad(const std::string& input);

struct Target {
  const char* name;
  void (*run)(const std::string&);
};
/// Every target by name (the folders of tests/fuzz/regressions/).
const std::vector<Target>& targets();

/// Runs `run` on the bytes, swallowing klimt::Error only. Warnings are silenced.
int one_input(void (*run)(const std::string&), const std::uint8_t* data, std::size_t size);

/// The temporary folder the targets write their files into (created once, removed at exit).
const std::string& scratch();

}  // namespace klimt::fuzz
