// Every error message of the robot readers, one table row each: the klimt YAML reader (with the
// dh_table shorthand, the couplings' expressions and the checks of compile() that a bad file
// reaches), the URDF reader, and load.cpp's file-level messages (load_robot(), save_robot()). A
// row is the file's text, a fragment only its site writes, and the line the message must name.
// Every message is asserted to start with "SOURCE:LINE: " (or "SOURCE: " where the reader knows no
// line), to name the file once and to be one line. Sites that no input reaches are listed, with
// why, where their table would have them.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "io/yaml_util.hpp"
#include "klimt/io.hpp"
#include "klimt/model.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

struct Row {
  std::string text;      ///< the file's content
  std::string fragment;  ///< a part of the message that only this site writes
  int line;              ///< the line the message names; 0: it names the file only
  bool check_meshes = true;
};

/// The message of the klimt::Error that `read` throws; a failure when it throws none, or
/// throws something else (then the reader let an input escape its messages).
std::string message_of(const std::function<void()>& read) {
  try {
    read();
  } catch (const Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a klimt::Error: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no error";
  return "";
}

/// Checks one message against its row.
void expect_message(const std::string& message, const std::string& source, const Row& row) {
  const std::string where = row.line > 0 ? source + ":" + std::to_string(row.line) + ": " : source + ": ";
  EXPECT_EQ(message.rfind(where, 0), 0u) << "does not start with '" << where << "': " << message;
  EXPECT_NE(message.find(row.fragment), std::string::npos) << "'" << row.fragment << "' not in: " << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << "more than one line: " << message;
  // A message wrapped twice names its file twice ("r.yaml:3: r.yaml:3: ...").
  EXPECT_EQ(message.find(source + ":", 1), std::string::npos) << "names the file twice: " << message;
}

// ---- klimt YAML ---------------------------------------------------------------------------

// A robot whose one link 'a' (line 3) has `fields`.
std::string one_link(const std::string& fields) {
  return "name: r\nlinks:\n  - {name: a, " + fields + "}\nbases: [{name: a}]\n";
}
// Links a and b, a carrying b through the successor of `fields` (line 5).
std::string successor(const std::string& fields) {
  return "name: r\nlinks:\n  - name: a\n    successors:\n      - {name: b, " + fields +
         "}\n  - {name: b, joint: {type: revolute}}\nbases: [{name: a}]\n";
}
// One link with the visual of `fields` (line 3).
std::string visual(const std::string& fields) { return one_link("visual: [{" + fields + "}]"); }
// A robot with a base 'a' whose own fields are `fields` (line 3).
std::string base(const std::string& fields) {
  return "name: r\nlinks: [{name: a}]\nbases:\n  - {name: a, " + fields + "}\n";
}
// An end effector of `fields` (line 5), carried by link a.
std::string end_effector(const std::string& fields) {
  return "name: r\nlinks: [{name: a, successors: [{name: t}]}]\nbases: [{name: a}]\nend_effectors:\n  - {" + fields +
         "}\n";
}
// A mount record of `fields` (line 5).
std::string mount(const std::string& fields) {
  return "name: r\nlinks: [{name: a}]\nbases: [{name: a}]\nmounts:\n  - {" + fields + "}\n";
}
// A DH table whose one row (line 5) has `fields` after its name.
std::string dh_row(const std::string& fields) {
  return "name: r\ndh_table:\n  convention: standard\n  rows:\n    - {name: a, " + fields + "}\n";
}
// A DH table of one row with the extra table keys of `fields` (line 5 on).
std::string dh_table(const std::string& fields) {
  return "name: r\ndh_table:\n  convention: standard\n  rows: [{name: a}]\n" + fields;
}

// What read_yaml_robot (yaml_robot_read.cpp, yaml_util.cpp, resources.cpp for meshes) writes.
// Not reachable, so not here: "robot: expected a map" (keys() of the top level, which read()
// has just found to be a map).
const std::vector<Row> kYamlReaderRows = {
    // The file as a whole.
    {"name: r\nlinks: [a, b\n", "invalid YAML", 3},
    {"name: r\nlinks:\n  - {name: a\n  - {name: b}\n", "invalid YAML", 4},
    // Nesting too deep for yaml-cpp is an error, not a stack overflow; so is a list that holds
    // itself where the reader recurses (steps).
    {"name: r\nlinks: " + std::string(100000, '['), "invalid YAML: nested more than", 2},
    {successor("steps: &s [{steps: *s}]"), "link 'a' successor 'b' step: unknown key 'steps'", 5},
    {"", "expected a robot description", 0},
    {"- a\n- b\n", "expected a robot description", 1},
    {"name: r\nlinkz: []\n", "robot: unknown key 'linkz' (expected one of: name, links,", 2},
    {"name: [r]\n", "robot: 'name' must be a text value", 1},
    {"name: r\nlinks: []\ndh_table: {convention: standard, rows: [{name: a}]}\n",
     "dh_table cannot be combined with links or bases", 3},
    {"name: r\nlinks: {a: 1}\n", "robot: 'links' must be a list", 2},
    {"name: r\nlinks: []\nbases: a\n", "robot: 'bases' must be a list", 3},
    {"name: r\nend_effectors: 1\n", "robot: 'end_effectors' must be a list", 2},
    {"name: r\nmounts: {}\n", "robot: 'mounts' must be a list", 2},
    // Links.
    {"name: r\nlinks:\n  - a\n", "link: needs a 'name'", 3},
    {"name: r\nlinks:\n  - {joint: {type: fixed}}\n", "link: needs a 'name'", 3},
    {"name: r\nlinks:\n  - {name: [a]}\n", "link: 'name' must be a text value", 3},
    {"name: r\nlinks:\n  - name: a\n    joint: {type: revolute}\n    valeu: 0.3\n",
     "link 'a': unknown key 'valeu' (expected one of: name, joint,", 5},
    {one_link("joint: revolute"), "link 'a' joint: expected a map", 3},
    {one_link("joint: {type: revolute, axes: [0, 0, 1]}"), "link 'a' joint: unknown key 'axes'", 3},
    {one_link("joint: {axis: [0, 0, 1]}"), "link 'a': joint needs a 'type'", 3},
    {one_link("joint: {type: [revolute]}"), "link 'a': 'type' must be a text value", 3},
    {one_link("joint: {type: revolut}"),
     "link 'a': unknown joint type 'revolut' (expected revolute, continuous, prismatic, fixed or floating)", 3},
    {one_link("joint: {type: revolute, axis: [0, 1]}"), "link 'a': 'axis' must be a list of 3 numbers", 3},
    {one_link("joint: {type: revolute, axis: [0, 0, z]}"), "link 'a': 'axis' is 'z' (expected a number)", 3},
    {one_link("joint: {type: revolute, axis: [0, 0, [1]]}"), "link 'a': 'axis' must be a number", 3},
    {one_link("joint: {type: revolute, name: [j]}"), "link 'a': 'joint name' must be a text value", 3},
    {one_link("value: abc"), "link 'a': 'value' is 'abc' (expected a number)", 3},
    {one_link("value: pi/"), "link 'a': 'value' is 'pi/' (expected a number)", 3},
    // Dependencies.
    {one_link("depends: b"), "link 'a' depends: expected a map", 3},
    {one_link("depends: {on: b, gain: 2}"), "link 'a' depends: unknown key 'gain'", 3},
    {one_link("depends: {multiplier: 2}"), "link 'a': depends needs 'on' (the links it depends on)", 3},
    {one_link("depends: {on: {b: 1}}"), "link 'a': 'on' must be a list", 3},
    {one_link("depends: {on: [[b]]}"), "link 'a': 'on' must be a text value", 3},
    {one_link("depends: {on: []}"), "link 'a': depends: 'on' is empty", 3},
    {one_link("depends: {on: b, fn: 2*x, offset: 1}"), "link 'a': depends: give either 'fn' or 'multiplier'/'offset'",
     3},
    {one_link("depends: {on: b, fn: ''}"), "link 'a': depends: 'fn' is empty", 3},
    {one_link("depends: {on: b, fn: [x]}"), "link 'a': 'fn' must be a text value", 3},
    {one_link("depends: {on: b, multiplier: two}"), "link 'a': 'multiplier' is 'two'", 3},
    {one_link("depends: {on: b, offset: [1]}"), "link 'a': 'offset' must be a number", 3},
    // Limits and mass.
    {one_link("limits: 1"), "link 'a' limits: expected a map", 3},
    {one_link("limits: {lowr: -1}"), "link 'a' limits: unknown key 'lowr' (expected one of: lower, upper,", 3},
    {one_link("limits: {lower: abc}"), "link 'a': 'lower' is 'abc' (expected a number)", 3},
    {one_link("limits: {effort: [1]}"), "link 'a': 'effort' must be a number", 3},
    {one_link("inertial: 1"), "link 'a' inertial: expected a map", 3},
    {one_link("inertial: {mass: 1, massa: 1}"), "link 'a' inertial: unknown key 'massa'", 3},
    {one_link("inertial: {com: [0, 0, 0]}"), "link 'a': inertial needs 'mass'", 3},
    {one_link("inertial: {mass: heavy}"), "link 'a': 'mass' is 'heavy'", 3},
    {one_link("inertial: {mass: 1, com: [0, 0]}"), "link 'a': 'com' must be a list of 3 numbers", 3},
    {one_link("inertial: {mass: 1, rpy: 0}"), "link 'a': 'rpy' must be a list of 3 numbers", 3},
    {one_link("inertial: {mass: 1, inertia: [1, 1, 1]}"),
     "link 'a': 'inertia' must be 6 numbers: ixx iyy izz ixy ixz iyz", 3},
    {one_link("inertial: {mass: 1, inertia: [1, 1, 1, 0, 0, q]}"), "link 'a': 'inertia' is 'q'", 3},
    // Geometry.
    {one_link("visual: {box: [1, 1, 1]}"), "link 'a': 'visual' must be a list", 3},
    {one_link("collision: {box: [1, 1, 1]}"), "link 'a': 'collision' must be a list", 3},
    {one_link("visual: [box]"), "link 'a' geometry: expected a map", 3},
    {visual("box: [1, 1, 1], colour: [1, 0, 0]"), "link 'a' geometry: unknown key 'colour'", 3},
    {visual("box: [1, 1]"), "link 'a': 'box' must be a list of 3 numbers", 3},
    {visual("cylinder: 1"), "link 'a' cylinder: expected a map", 3},
    {visual("cylinder: {radius: 1, length: 1, height: 2}"), "link 'a' cylinder: unknown key 'height'", 3},
    {visual("cylinder: {length: 1}"), "link 'a': cylinder needs 'radius'", 3},
    {visual("cylinder: {radius: 1}"), "link 'a': cylinder needs 'length'", 3},
    {visual("cylinder: {radius: r, length: 1}"), "link 'a': 'radius' is 'r'", 3},
    {visual("cylinder: {radius: 1, length: l}"), "link 'a': 'length' is 'l'", 3},
    {visual("sphere: big"), "link 'a': 'sphere' is 'big'", 3},
    {visual("sphere: {radius: 1, length: 2}"), "link 'a' sphere: unknown key 'length' (expected one of: radius)", 3},
    {visual("sphere: {}"), "link 'a': sphere needs 'radius'", 3},
    {visual("capsule: {radius: 1}"), "link 'a': capsule needs 'length'", 3},
    {visual("mesh: {file: m.stl, size: 2}"), "link 'a' mesh: unknown key 'size'", 3},
    {visual("mesh: {scale: [1, 1, 1]}"), "link 'a': mesh needs 'file'", 3},
    {visual("mesh: {file: [m.stl]}"), "link 'a': 'file' must be a text value", 3},
    {visual("mesh: {file: m.stl, scale: 2}"), "link 'a': 'scale' must be a list of 3 numbers", 3, false},
    {visual("mesh: gone.stl"), "link 'a': mesh 'gone.stl' not found; searched: ", 3},
    {visual("mesh: {file: ''}"), "link 'a': mesh '' not found (empty mesh reference)", 3},
    {visual("mesh: package://pkg"), "mesh 'package://pkg' not found (a package URI needs the form package://PACKAGE/PATH)",
     3},
    {visual("mesh: file://"), "mesh 'file://' not found (empty file URI)", 3},
    {visual("origin: {xyz: [0, 0, 0]}"), "link 'a': a geometry needs exactly one of box, cylinder, sphere, capsule, mesh, cad",
     3},
    {visual("box: [1, 1, 1], sphere: 1"), "a geometry needs exactly one of", 3},
    {visual("box: [1, 1, 1], origin: 1"), "link 'a' origin: expected a map", 3},
    {visual("box: [1, 1, 1], origin: {xyz: [0, 0, 0], rot: [0, 0, 0]}"),
     "link 'a' origin: unknown key 'rot' (expected one of: xyz, rpy)", 3},
    {visual("box: [1, 1, 1], origin: {xyz: [0, 0]}"), "link 'a': 'xyz' must be a list of 3 numbers", 3},
    {visual("box: [1, 1, 1], origin: {rpy: [0, 0, yaw]}"), "link 'a': 'rpy' is 'yaw'", 3},
    {visual("box: [1, 1, 1], color: [1, 0]"), "link 'a': 'color' must be [r, g, b] or [r, g, b, a]", 3},
    {visual("box: [1, 1, 1], color: [1, 0, red]"), "link 'a': 'color' is 'red'", 3},
    {visual("box: [1, 1, 1], material: [steel]"), "link 'a': 'material' must be a text value", 3},
    {visual("box: [1, 1, 1], name: [v]"), "link 'a': 'name' must be a text value", 3},
    // Extras.
    {one_link("extras: [1]"), "link 'a': 'extras' must be a map", 3},
    {one_link("extras: {[k]: 1}"), "link 'a': 'extras key' must be a text value", 3},
    // Successors and their attributes.
    {one_link("successors: b"), "link 'a': 'successors' must be a list", 3},
    {one_link("successors: [b]"), "link 'a': a successor needs a 'name'", 3},
    {successor("origen: {xyz: [0, 0, 1]}"), "link 'a' successor: unknown key 'origen'", 5},
    {"name: r\nlinks:\n  - {name: a, successors: [{name: [b]}]}\n", "link 'a': 'successor name' must be a text value",
     3},
    {successor("closure: [point]"), "link 'a': 'closure' must be a text value", 5},
    {successor("origin: {xyz: [0, 0, 1]}, dh: {a: 1}, convention: standard"),
     "link 'a' successor 'b': give one of origin, dh or steps", 5},
    {successor("dh: {a: 1}"),
     "link 'a' successor 'b': a DH attribute needs 'convention: standard' or 'convention: modified'", 5},
    {successor("dh: {a: 1}, convention: [standard]"), "link 'a' successor 'b': 'convention' must be a text value", 5},
    {successor("dh: {a: 1}, convention: craig"),
     "link 'a' successor 'b': convention 'craig' (expected standard or modified)", 5},
    {successor("dh: 1, convention: standard"), "link 'a' successor 'b' dh: expected a map", 5},
    {successor("dh: {a: 1, r: 2}, convention: standard"),
     "link 'a' successor 'b' dh: unknown key 'r' (expected one of: a, alpha, d, theta)", 5},
    {successor("dh: {alpha: x}, convention: standard"), "link 'a' successor 'b': 'alpha' is 'x'", 5},
    {successor("convention: standard"), "link 'a' successor 'b': 'convention' without 'dh'", 5},
    {successor("steps: {origin: {}}"), "link 'a' successor 'b': 'steps' must be a list", 5},
    {successor("steps: [1]"), "link 'a' successor 'b' step: expected a map", 5},
    {successor("steps: [{origin: {xyz: [0, 0, 1]}, closure: fixed}]"),
     "link 'a' successor 'b' step: unknown key 'closure' (expected one of: origin, dh, convention)", 5},
    // Bases.
    {"name: r\nlinks: [{name: a}]\nbases:\n  - a\n", "base: needs a 'name' (the link or end effector it carries)", 4},
    {"name: r\nlinks: [{name: a}]\nbases:\n  - {name: [a]}\n", "base: 'name' must be a text value", 4},
    {base("origin: {xyz: [0, 0, 1]}, closure: fixed"), "base 'a': unknown key 'closure'", 4},
    {base("dh: {d: 1}"), "base 'a': a DH attribute needs 'convention: standard' or 'convention: modified'", 4},
    {base("origin: {xyz: [0, 0, up]}"), "base 'a': 'xyz' is 'up'", 4},
    // End effectors.
    {end_effector("kind: RTCP"), "end effector: needs a 'name'", 5},
    {end_effector("name: [t], kind: RTCP"), "end effector: 'name' must be a text value", 5},
    {end_effector("name: t, kind: RTCP, origin: {}"), "end effector 't': unknown key 'origin' (expected one of: name, kind)",
     5},
    {end_effector("name: t"), "end effector 't': needs 'kind: RTCP' or 'kind: VTCP'", 5},
    {end_effector("name: t, kind: [RTCP]"), "end effector 't': 'kind' must be a text value", 5},
    {end_effector("name: t, kind: TCP"), "end effector 't': kind 'TCP' (expected RTCP or VTCP)", 5},
    // Mount records.
    {"name: r\nlinks: [{name: a}]\nbases: [{name: a}]\nmounts:\n  - m1\n", "mount: expected a map", 5},
    {mount("guest: g, rtcp: {name: t}, host: a"), "mount: unknown key 'host'", 5},
    {mount("guest: g"), "mount: needs 'guest' and 'rtcp'", 5},
    {mount("guest: [g], rtcp: {name: t}"), "mount: 'guest' must be a text value", 5},
    {mount("guest: g, rtcp: {name: t}, host_link: [a]"), "mount 'g': 'host_link' must be a text value", 5},
    {mount("guest: g, rtcp: t"), "mount 'g' rtcp: expected a map", 5},
    {mount("guest: g, rtcp: {name: t, kind: RTCP}"), "mount 'g' rtcp: unknown key 'kind'", 5},
    {mount("guest: g, rtcp: {origin: {xyz: [0, 0, 1]}}"), "mount 'g': rtcp needs a 'name'", 5},
    {mount("guest: g, rtcp: {name: [t]}"), "mount 'g': 'rtcp name' must be a text value", 5},
    {mount("guest: g, rtcp: {name: t, dh: {a: 1}}"),
     "mount 'g' rtcp: a DH attribute needs 'convention: standard' or 'convention: modified'", 5},
    {mount("guest: g, rtcp: {name: t}, guest_bases: b"), "mount 'g': 'guest_bases' must be a list", 5},
    {mount("guest: g, rtcp: {name: t}, guest_bases: [b]"), "base: needs a 'name'", 5},
    {mount("guest: g, rtcp: {name: t}, renamed: [a]"), "mount 'g': 'renamed' must be a map new: old", 5},
    {mount("guest: g, rtcp: {name: t}, renamed: {a: [b]}"), "mount 'g': 'renamed' must be a text value", 5},
    {mount("guest: g, rtcp: {name: t}, links: a"), "mount 'g': 'links' must be a list", 5},
    {mount("guest: g, rtcp: {name: t}, links: [[a]]"), "mount 'g': 'links' must be a text value", 5},
    {mount("guest: g, rtcp: {name: t}, end_effectors: [{t: 1}]"), "mount 'g': 'end_effectors' must be a text value", 5},
    // The DH table shorthand.
    {"name: r\ndh_table: 1\n", "dh_table: expected a map", 2},
    {"name: r\ndh_table:\n  convention: standard\n  row: []\n", "dh_table: unknown key 'row'", 4},
    {"name: r\ndh_table:\n  rows: [{name: a}]\n",
     "dh_table: a DH attribute needs 'convention: standard' or 'convention: modified'", 3},
    {"name: r\ndh_table:\n  convention: dh\n  rows: [{name: a}]\n", "dh_table: convention 'dh' (expected standard or modified)",
     3},
    {"name: r\ndh_table:\n  convention: standard\n  rows: {a: 1}\n", "dh_table: 'rows' must be a list", 4},
    {"name: r\ndh_table:\n  convention: standard\n  rows: []\n", "dh_table: 'rows' is empty", 3},
    {"name: r\ndh_table:\n  convention: standard\n", "dh_table: 'rows' is empty", 3},
    {dh_table("  base: 1\n"), "dh_table base: expected a map", 5},
    {dh_table("  base: {rpy: [0, 0, 0]}\n"), "dh_table base: unknown key 'rpy' (expected one of: origin)", 5},
    {dh_table("  base: {origin: {xyz: [0, 0]}}\n"), "dh_table base: 'xyz' must be a list of 3 numbers", 5},
    {"name: r\ndh_table:\n  convention: standard\n  rows:\n    - a\n", "dh_table: a row needs a 'name'", 5},
    {"name: r\ndh_table:\n  convention: standard\n  rows:\n    - {name: [a]}\n", "dh_table row: 'name' must be a text value",
     5},
    {dh_row("offset: 1"), "dh_table row 'a': unknown key 'offset' (expected one of: name, type, a,", 5},
    {dh_row("type: [prismatic]"), "dh_table row 'a': 'type' must be a text value", 5},
    {dh_row("type: slider"), "dh_table row 'a': unknown joint type 'slider'", 5},
    {dh_row("joint_name: [j1]"), "dh_table row 'a': 'joint_name' must be a text value", 5},
    {dh_row("a: one"), "dh_table row 'a': 'a' is 'one'", 5},
    {dh_row("alpha: [0]"), "dh_table row 'a': 'alpha' must be a number", 5},
    {dh_row("d: x"), "dh_table row 'a': 'd' is 'x'", 5},
    {dh_row("theta: x"), "dh_table row 'a': 'theta' is 'x'", 5},
    {dh_row("value: x"), "dh_table row 'a': 'value' is 'x'", 5},
    {dh_row("limits: {upper: x}"), "dh_table row 'a': 'upper' is 'x'", 5},
    {dh_row("inertial: {com: [0, 0, 0]}"), "dh_table row 'a': inertial needs 'mass'", 5},
    {dh_row("visual: [{}]"), "dh_table row 'a': a geometry needs exactly one of", 5},
    {dh_row("collision: [{box: 1}]"), "dh_table row 'a': 'box' must be a list of 3 numbers", 5},
    {dh_table("  end_effector: tool\n"), "dh_table end_effector: expected a map", 5},
    {dh_table("  end_effector: {name: t, frame: 1}\n"), "dh_table end_effector: unknown key 'frame'", 5},
    {dh_table("  end_effector: {kind: RTCP}\n"), "dh_table end_effector: needs a 'name'", 5},
    {dh_table("  end_effector: {name: [t]}\n"), "end effector: 'name' must be a text value", 5},
    {dh_table("  end_effector: {name: t, kind: [VTCP]}\n"), "end effector 't': 'kind' must be a text value", 5},
    {dh_table("  end_effector: {name: t, kind: TCP}\n"), "end effector 't': kind 'TCP' (expected RTCP or VTCP)", 5},
    {dh_table("  end_effector: {name: t, origin: {xyz: 1}}\n"), "dh_table end_effector: 'xyz' must be a list of 3 numbers",
     5},
    // The datasheet section (the library's catalogue).
    {"name: r\ndatasheet: [1]\n", "datasheet: expected a map", 2},
    {"name: r\ndatasheet: {kind: arm, sources: [s], colour: red}\n", "datasheet: unknown key 'colour'", 2},
    {"name: r\ndatasheet: {sources: [s]}\n", "datasheet: needs 'kind: arm' or 'kind: gripper'", 2},
    {"name: r\ndatasheet:\n  kind: robot\n  sources: [s]\n", "datasheet: kind 'robot' (expected arm or gripper)", 3},
    {"name: r\ndatasheet:\n  kind: arm\n  maker: [a]\n  sources: [s]\n", "datasheet: 'maker' must be a text value", 4},
    {"name: r\ndatasheet:\n  kind: arm\n  payload: -1\n  sources: [s]\n", "datasheet: 'payload' is -1 (expected a positive number)", 4},
    {"name: r\ndatasheet:\n  kind: arm\n  reach: .inf\n  sources: [s]\n", "datasheet: 'reach'", 4},
    {"name: r\ndatasheet:\n  kind: gripper\n  grip_force: [1, 2, 3]\n  sources: [s]\n",
     "datasheet: 'grip_force' must be a number or [min, max] in N", 4},
    {"name: r\ndatasheet:\n  kind: gripper\n  grip_force: [9, 2]\n  sources: [s]\n", "datasheet: 'grip_force' [9, 2]: min above max", 4},
    {"name: r\ndatasheet:\n  kind: arm\n  reach_point: tool\n  sources: [s]\n",
     "datasheet: reach_point 'tool' is neither a link nor an end effector of the chain", 4},
    {"name: r\ndatasheet:\n  kind: arm\n  reach_from: tool\n  sources: [s]\n", "(nor 'axis1')", 4},
    {"name: r\ndatasheet: {kind: arm}\n", "datasheet: needs 'sources'", 2},
    {"name: r\ndatasheet:\n  kind: arm\n  sources: []\n", "datasheet: 'sources' is empty", 4},
    // The robot's collision switches: decompose, and the pairs self-collision leaves out.
    {one_link("") + "collision: {}\n", "collision: needs 'decompose: auto|hull' or 'ignore", 5},
    {one_link("") + "collision:\n  decompose: maybe\n", "collision: decompose 'maybe' (expected auto or hull)", 6},
    {one_link("") + "collision:\n  ignore:\n    - [a]\n", "collision: ignore: expected a pair of link names", 7},
    {one_link("") + "collision:\n  ignore:\n    - [a, elbow]\n", "collision: ignore: no link 'elbow'", 7},
    {one_link("") + "collision:\n  ignore:\n    - [a, a]\n", "collision: ignore: a link paired with itself ('a')", 7},
};

// What compile() (model/compile.cpp, model/coupling.cpp) writes for a file the reader accepts.
// model/checks.hpp checks the arguments of the algorithms' calls, which no file reaches
// (checks_test.cpp has them); decompose()'s "has no path to a base" comes after compile()'s own.
const std::vector<Row> kYamlCompileRows = {
    // Numbers that must be finite (the reader lets .inf and .nan through: limits may be infinite).
    {one_link("joint: {type: revolute}, value: .nan"), "link 'a': value is nan (must be a finite number)", 3},
    {one_link("joint: {type: revolute, axis: [0, .inf, 1]}"), "link 'a': joint axis[1] is inf (must be a finite number)",
     3},
    {one_link("joint: {type: revolute}, limits: {lower: .nan}"), "link 'a': limit lower is nan", 3},
    {one_link("inertial: {mass: .inf}"), "link 'a': mass is inf", 3},
    {one_link("inertial: {mass: 1, com: [0, 0, .nan]}"), "link 'a': inertial origin xyz[2] is nan", 3},
    {one_link("inertial: {mass: 1, rpy: [-.inf, 0, 0]}"), "link 'a': inertial origin rpy[0] is -inf", 3},
    {one_link("inertial: {mass: 1, inertia: [1, 1, 1, .nan, 0, 0]}"), "link 'a': inertia is nan", 3},
    {visual("box: [1, .inf, 1]"), "link 'a': geometry size[1] is inf", 3},
    {visual("sphere: .nan"), "link 'a': geometry radius is nan", 3},
    {visual("cylinder: {radius: 1, length: .inf}"), "link 'a': geometry length is inf", 3},
    {visual("box: [1, 1, 1], origin: {rpy: [0, .nan, 0]}"), "link 'a': geometry origin rpy[1] is nan", 3},
    {visual("mesh: {file: m.stl, scale: [1, 1, .nan]}"), "link 'a': mesh scale[2] is nan", 3, false},
    {successor("origin: {xyz: [.inf, 0, 0]}"), "link 'a': origin xyz[0] is inf", 5},
    {successor("dh: {theta: .nan}, convention: modified"), "link 'a': dh theta is nan", 5},
    {base("origin: {rpy: [0, 0, .inf]}"), "base 'a': origin rpy[2] is inf", 4},
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}}\n  - {name: b, joint: {type: revolute}, depends: {on: a, "
     "multiplier: .nan}}\nbases: [{name: a}, {name: b}]\n",
     "link 'b': dependency multiplier is nan", 4},
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}}\n  - {name: b, joint: {type: revolute}, depends: {on: a, "
     "offset: -.inf}}\nbases: [{name: a}, {name: b}]\n",
     "link 'b': dependency offset is -inf", 4},
    // Elements on their own.
    {visual("box: [1, -1, 1]"), "link 'a': geometry dimensions must not be negative", 3},
    {visual("mesh: ''"), "link 'a': mesh without a file name", 3, false},
    {"name: r\nlinks:\n  - {name: a}\n  - {name: ''}\nbases: [{name: a}]\n", "a link without a name", 4},
    {one_link("joint: {type: prismatic, axis: [0, 0, 0]}"), "link 'a': joint axis is zero", 3},
    {one_link("joint: {type: revolute}, limits: {velocity: 0}"), "link 'a': limit velocity is 0 (must be positive)", 3},
    {one_link("joint: {type: revolute}, limits: {acceleration: -1}"), "link 'a': limit acceleration is -1 (must be positive)",
     3},
    {one_link("joint: {type: revolute}, limits: {jerk: -2}"), "link 'a': limit jerk is -2", 3},
    {one_link("joint: {type: revolute}, limits: {effort: 0}"), "link 'a': limit effort is 0", 3},
    {one_link("joint: {type: revolute}, limits: {lower: 1, upper: -1}"),
     "link 'a': lower limit 1 is above upper limit -1", 3},
    {one_link("inertial: {mass: -2}"), "link 'a': negative mass -2", 3},
    {one_link("inertial: {mass: 1, inertia: [1, -0.5, 1, 0, 0, 0]}"), "link 'a': negative principal inertia -0.5", 3},
    // Names.
    {"name: r\nlinks:\n  - {name: a}\n  - {name: a}\nbases: [{name: a}]\n", "duplicate link name 'a'", 4},
    {end_effector("name: '', kind: RTCP"), "an end effector without a name", 5},
    {"name: r\nlinks: [{name: a, successors: [{name: t}]}]\nbases: [{name: a}]\nend_effectors:\n  - {name: t, kind: RTCP}\n"
     "  - {name: t, kind: VTCP}\n",
     "duplicate end effector name 't'", 6},
    {"name: r\nlinks: [{name: a}]\nbases: [{name: a}]\nend_effectors:\n  - {name: a, kind: RTCP}\n",
     "'a' is both a link and an end effector", 5},
    {"name: r\nlinks: [{name: a}]\nbases:\n  - {name: a}\n  - {name: a}\n", "duplicate base 'a'", 5},
    {"name: r\nlinks: [{name: a}]\nbases:\n  - {name: b}\n", "base 'b': no link or end effector of that name", 4},
    {"name: r\nlinks:\n  - name: a\n    successors:\n      - {name: a}\nbases: [{name: a}]\n",
     "link 'a' names itself as successor", 5},
    {"name: r\nlinks:\n  - name: a\n    successors:\n      - {name: b}\n      - {name: b}\n  - {name: b}\nbases: [{name: "
     "a}]\n",
     "link 'a': successor 'b' listed twice", 6},
    {"name: r\nlinks:\n  - name: a\n    successors:\n      - {name: c}\nbases: [{name: a}]\n",
     "link 'a': unknown successor 'c'", 5},
    {successor("closure: loose"), "link 'a': successor 'b': closure 'loose' (expected point or fixed)", 5},
    {"name: r\nlinks: [{name: a}]\nbases: [{name: a}]\nend_effectors:\n  - {name: t, kind: RTCP}\n",
     "end effector 't' is not attached to a link or base", 5},
    {"name: r\nlinks: [{name: a, successors: [{name: t}]}]\nbases: [{name: a}, {name: t}]\nend_effectors:\n  - {name: t, "
     "kind: VTCP}\n",
     "end effector 't' is attached 2 times", 5},
    // The structure.
    {"name: r\nlinks: [{name: a}]\n", "chain 'r' has no base", 0},
    {"name: r\nlinks:\n  - {name: a}\n  - {name: b}\nbases: [{name: a}]\n", "link 'b' has no path to a base", 4},
    // Dependencies and their expressions.
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}}\n  - {name: b, depends: {on: a}}\nbases: [{name: a}, {name: "
     "b}]\n",
     "link 'b': a fixed joint cannot depend on others", 4},
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}}\n  - {name: b, joint: {type: revolute}, depends: {on: c}}\n"
     "bases: [{name: a}, {name: b}]\n",
     "link 'b': dependency on unknown link 'c'", 4},
    {"name: r\nlinks:\n  - {name: a}\n  - {name: b, joint: {type: revolute}, depends: {on: a}}\nbases: [{name: a}, {name: "
     "b}]\n",
     "link 'b': depends on link 'a', which has no revolute, continuous or prismatic joint", 4},
    {"name: r\nlinks:\n  - {name: a, joint: {type: floating}}\n  - {name: b, joint: {type: revolute}, depends: {on: a}}\n"
     "bases: [{name: a}, {name: b}]\n",
     "link 'b': depends on link 'a', which has no revolute", 4},
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}}\n  - {name: b, joint: {type: revolute}, depends: {on: b}}\n"
     "bases: [{name: a}, {name: b}]\n",
     "link 'b': depends on itself", 4},
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}}\n  - {name: b, joint: {type: revolute}}\n  - {name: c, "
     "joint: {type: revolute}, depends: {on: [a, b], multiplier: 2}}\nbases: [{name: a}, {name: b}, {name: c}]\n",
     "link 'c': a dependency without 'fn' needs exactly one input, has 2", 5},
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}, depends: {on: b}}\n  - {name: b, joint: {type: revolute}, "
     "depends: {on: a}}\nbases: [{name: a}, {name: b}]\n",
     "dependency cycle: 'a' -> 'b' -> 'a'", 3},
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}}\n  - {name: b, joint: {type: revolute}, depends: {on: a, fn: "
     "'2*x +'}}\nbases: [{name: a}, {name: b}]\n",
     "link 'b': expression '2*x +': ", 4},
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}}\n  - {name: b, joint: {type: revolute}, depends: {on: a, fn: "
     "'2*y'}}\nbases: [{name: a}, {name: b}]\n",
     "link 'b': expression '2*y': ", 4},
    {"name: r\nlinks:\n  - {name: a, joint: {type: revolute}}\n  - {name: b, joint: {type: revolute}, depends: {on: a, fn: "
     "'sqrt(x - 1)'}}\nbases: [{name: a}, {name: b}]\n",
     "link 'b': dependency gives nan at the initial configuration", 4},
};

using ReaderErrors = test::Fixture;

// Runs a table through `read` ("SOURCE" is the name the rows' messages must start with).
void run_rows(const std::vector<Row>& rows, const std::string& source,
              const std::function<void(const Row&)>& read, const std::function<std::vector<std::string>()>& take_warnings) {
  for (const Row& row : rows) {
    SCOPED_TRACE("row '" + row.fragment + "', input:\n" + row.text);
    expect_message(message_of([&] { read(row); }), source, row);
    // A row's input is bad in one way only: it warns of nothing else.
    for (const std::string& w : take_warnings()) ADD_FAILURE() << "warning: " << w;
  }
}

TEST_F(ReaderErrors, YamlRobotEveryMessage) {
  auto read = [](const Row& row) {
    LoadOptions options;
    options.check_meshes = row.check_meshes;
    compile(read_yaml_robot(row.text, "r.yaml", options));
  };
  run_rows(kYamlReaderRows, "r.yaml", read, [this] { return take_warnings(); });
  run_rows(kYamlCompileRows, "r.yaml", read, [this] { return take_warnings(); });
}

// yaml_util's helpers where robot files do not reach them (the scene and program readers do): a
// list of three finite numbers, and a number asked of an absent node.
TEST_F(ReaderErrors, YamlHelpersEveryMessage) {
  const YAML::Node doc = detail::load_yaml("v: [1, 2]\nw: [1, .inf, 2]\nx: [1, [2], 3]\n", "h.yaml");
  expect_message(message_of([&] { detail::yaml_vec3(doc["v"], "h.yaml", "'v'"); }), "h.yaml",
                 {"", "'v' must be a list of 3 numbers", 1});
  expect_message(message_of([&] { detail::yaml_vec3(doc["w"], "h.yaml", "'w'"); }), "h.yaml",
                 {"", "'w' is '.inf' (expected a finite number)", 2});
  expect_message(message_of([&] { detail::yaml_vec3(doc["x"], "h.yaml", "'x'"); }), "h.yaml",
                 {"", "'x' must be a number", 3});
  // An absent key of a const map has no line (and yaml-cpp would throw for its mark).
  expect_message(message_of([&] { detail::yaml_number(doc["none"], "h.yaml", "'none'"); }), "h.yaml",
                 {"", "'none' must be a number", 0});
}

// ---- URDF ---------------------------------------------------------------------------------

const char* kMass = R"(<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>)";

// Link a carrying link b (line 3) on joint j (line 4, its <limit> of attributes `limit` on line 6),
// with `extra` in the joint on line 7 and `inertial` as b's mass.
const char* kLimits = R"(lower="-1" upper="1" effort="1" velocity="1")";
std::string urdf_joint(const std::string& extra, const std::string& type = "revolute",
                       const std::string& limit = kLimits, const std::string& inertial = kMass) {
  return "<robot name=\"r\">\n  <link name=\"a\"/>\n  <link name=\"b\">" + inertial + "</link>\n  <joint name=\"j\" type=\"" +
         type + "\">\n    <parent link=\"a\"/><child link=\"b\"/>\n    <limit " + limit + "/>\n    " + extra + "\n  </joint>\n</robot>\n";
}
// One link with `geometry` in its visual (line 3).
std::string urdf_visual(const std::string& geometry) {
  return "<robot name=\"r\">\n  <link name=\"a\">\n    <visual><geometry>" + geometry +
         "</geometry></visual>\n  </link>\n</robot>\n";
}
// Links a, b, c on joints jb (line 5) and jc (line 10), each with the extra XML given (lines 8, 13).
std::string urdf_two_joints(const std::string& jb, const std::string& jc, const std::string& jc_type = "revolute") {
  std::string s = "<robot name=\"r\">\n  <link name=\"a\"/>\n  <link name=\"b\">" + std::string(kMass) +
                  "</link>\n  <link name=\"c\">" + kMass + "</link>\n";
  const std::string names[] = {"b", "c"}, parents[] = {"a", "b"}, extra[] = {jb, jc}, types[] = {"revolute", jc_type};
  for (int i = 0; i < 2; ++i)
    s += "  <joint name=\"j" + names[i] + "\" type=\"" + types[i] + "\">\n    <parent link=\"" + parents[i] +
         "\"/><child link=\"" + names[i] + "\"/>\n    <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>\n    " +
         extra[i] + "\n  </joint>\n";
  return s + "</robot>\n";
}

// What read_urdf (urdf_read.cpp; urdfdom's own messages; resources.cpp for meshes) writes. Not
// reachable, so not here (urdfdom 3 and this reader walk the same TinyXML document):
//  - "urdfdom rejected the file": urdfdom logs an error on every path that returns no model, and
//    an exception out of urdf::parseURDF (caught like an error) no input brings about either;
//  - "joint/link 'X': not read by urdfdom": urdfdom reads every <joint>/<link> child of <robot> or
//    fails with its own message (no name, a name twice);
//  - "urdfdom read N of M <visual>/<collision> elements": a visual or collision that urdfdom
//    cannot read fails the whole link with its own message.
const std::vector<Row> kUrdfRows = {
    // The file as a whole.
    {"", "invalid URDF: the file is empty", 0},
    {" \n\t\r\n", "invalid URDF: the file is empty", 0},
    {std::string("<robot name=\"r\">\0</robot>", 24), "invalid URDF: not a text file (binary data at byte 16)", 0},
    {"just some text\n", "invalid URDF: no XML element found (not an XML file?)", 0},
    {"<robot name=\"r\">\n<link name=\"a\">\n</robot>\n", "invalid URDF: Error reading end tag.", 3},
    {"<robot name=\"r\">\n  <link name=\"a\"/>\n", "invalid URDF: Error reading end tag.", 3},
    {"<robot name=\"r\"", "invalid URDF: Error parsing Element.", 1},
    // TinyXML knows no line for some ends of the text.
    {"<robot name=\"r\">", "invalid URDF: Error reading Element value. (the file ends early: truncated?)", 0},
    {"<robot name=\"r\">\n  <link name=\"a\"/>\n</robot", "invalid URDF: Error reading end tag. (the file ends early",
     0},
    {"<model name=\"x\"/>\n", "invalid URDF: no <robot> element", 0},
    // urdfdom's messages: it knows no lines.
    {"<robot>\n  <link name=\"a\"/>\n</robot>\n", "invalid URDF: No name given for the robot.", 0},
    {"<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/></robot>",
     "invalid URDF: Failed to find root link: Two root links found: [a] and [b]", 0},
    {urdf_joint("", "slider"), "invalid URDF: Joint [j] has no known type [slider]", 0},
    {"<robot name=\"r\">\n  <link name=\"a\"/>\n  <link name=\"b\"/>\n  <joint name=\"j\" type=\"revolute\">\n"
     "    <parent link=\"a\"/><child link=\"b\"/>\n  </joint>\n</robot>\n",
     "invalid URDF: Joint [j] is of type REVOLUTE but it does not specify limits", 0},
    {urdf_joint("<origin xyz=\"1 2\"/>"),
     "invalid URDF: Parser found 2 elements but 3 expected while parsing vector [1 2]; Malformed parent origin", 0},
    // This reader's own, at the element's line. urdfdom reads 1e-400 as 0; the reader refuses it.
    {urdf_joint("<origin xyz=\"1e-400 0 0\"/>"), "<origin> xyz=\"1e-400 0 0\" is not three numbers", 7},
    {urdf_joint("<axis xyz=\"0 1e-400 1\"/>"), "<axis> xyz=\"0 1e-400 1\" is not three numbers", 7},
    {urdf_joint("", "revolute", R"(lower="2" upper="1" effort="1" velocity="1")"), "joint 'j': lower limit 2 is above upper limit 1", 6},
    {urdf_joint("", "revolute", kLimits,
                "\n    <inertial>\n      <mass value=\"-1\"/>\n      <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" "
                "izz=\"1\"/>\n    </inertial>\n  "),
     "link 'b': negative mass -1", 5},
    {urdf_joint("", "planar"),
     "joint 'j': type 'planar' is not supported (revolute, continuous, prismatic, fixed, floating)", 4},
    {urdf_joint("<mimic joint=\"k\" multiplier=\"2\"/>"), "joint 'j': mimic refers to unknown joint 'k'", 7},
    {urdf_two_joints("<mimic joint=\"jc\"/>", "", "fixed"), "joint 'jb': mimic refers to joint 'jc', which is fixed", 8},
    {urdf_two_joints("<mimic joint=\"jc\"/>", "<mimic joint=\"jb\"/>"), "joint 'jb': mimic cycle: jb -> jc -> jb", 8},
    {urdf_joint("<mimic joint=\"j\"/>"), "joint 'j': mimic cycle: j -> j", 7},
    // Meshes, at the <mesh>'s line.
    {urdf_visual("<mesh filename=\"gone.stl\"/>"), "link 'a': mesh 'gone.stl' not found; searched: ", 3},
    {urdf_visual("<mesh filename=\"package://pkg\"/>"),
     "link 'a': mesh 'package://pkg' not found (a package URI needs the form package://PACKAGE/PATH)", 3},
    {urdf_visual("<mesh filename=\"file://\"/>"), "link 'a': mesh 'file://' not found (empty file URI)", 3},
    {urdf_visual("<mesh filename=\"\"/>"), "link 'a': mesh '' not found (empty mesh reference)", 3},
    // compile()'s checks, at the line of the <link> (or of the <joint> for its origin).
    {urdf_joint("<axis xyz=\"0 0 0\"/>"), "link 'b': joint axis is zero", 3},
    {urdf_joint("", "revolute", R"(lower="-1" upper="1" effort="1" velocity="-2")"),
     "link 'b': limit velocity is -2 (must be positive)", 3},
    {urdf_joint("", "revolute", kLimits,
                R"(<inertial><mass value="1"/><inertia ixx="-1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>)"),
     "link 'b': negative principal inertia -1", 3},
    {urdf_visual("<box size=\"1 -1 1\"/>"), "link 'a': geometry dimensions must not be negative", 2},
};

TEST_F(ReaderErrors, UrdfEveryMessage) {
  run_rows(kUrdfRows, "r.urdf", [](const Row& row) {
    LoadOptions options;
    options.check_meshes = row.check_meshes;
    compile(read_urdf(row.text, "r.urdf", options));
  }, [this] { return take_warnings(); });
}

// ---- load_robot: the file itself ----------------------------------------------------------

TEST_F(ReaderErrors, LoadRobotEveryMessage) {
  const test::TempDir dir("klimt_reader_errors");
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = (dir / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  };
  auto expect = [&](const std::string& path, const std::string& fragment, int line = 0) {
    SCOPED_TRACE(path);
    expect_message(message_of([&] { load_robot(path); }), path, {"", fragment, line});
  };
  expect(write("r.txt", "name: r\n"),
         "unknown robot file type '.txt' (expected .urdf, .xml, .yaml, .yml, or an OpenHRP .wrl)");
  expect(write("r", "name: r\n"), "unknown robot file type '' (expected .urdf, .xml, .yaml, .yml, or an OpenHRP .wrl)");
  expect((dir / "gone.yaml").string(), "no such file");
  std::filesystem::create_directory(dir / "folder.urdf");
  expect((dir / "folder.urdf").string(), "no such file");
  expect(write("nul.yaml", std::string("name: r\0\n", 9)), "not a text file (binary data)");
  expect(write("nul.URDF", std::string("<robot\0", 7)), "not a text file (binary data)");
  // The readers name the file's path, with the line.
  expect(write("bad.yml", "name: r\nlinks: 1\n"), "robot: 'links' must be a list", 2);
  expect(write("bad.xml", "<robot name=\"r\">\n  <link name=\"a\"/>\n  <joint name=\"j\" type=\"planar\">\n"
                          "    <parent link=\"a\"/><child link=\"b\"/>\n  </joint>\n  <link name=\"b\"/>\n</robot>\n"),
         "joint 'j': type 'planar' is not supported", 3);
  // A file that exists but cannot be opened: with no file descriptor left (which even root cannot
  // get around, unlike a mode of 000), the open fails where stat() succeeds.
  const std::string readable = write("ok.yaml", "name: r\nlinks: [{name: a}]\nbases: [{name: a}]\n");
  rlimit limit{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &limit), 0);
  const int next_fd = ::open("/dev/null", O_RDONLY);  // the lowest free descriptor
  ASSERT_GE(next_fd, 0);
  ::close(next_fd);
  rlimit lowered = limit;
  lowered.rlim_cur = static_cast<rlim_t>(next_fd);
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &lowered), 0);
  const std::string message = message_of([&] { load_robot(readable); });
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &limit), 0);
  expect_message(message, readable, {"", "cannot be read (Too many open files)", 0});
}

// load.cpp's other half, save_robot(): what the writing of a file can meet.
TEST_F(ReaderErrors, SaveRobotEveryMessage) {
  const test::TempDir dir("klimt_writer_errors");
  const Chain chain = read_yaml_robot("name: r\nlinks: [{name: a}]\nbases: [{name: a}]\n", "r.yaml");
  auto expect = [&](const std::string& path, const std::string& fragment) {
    SCOPED_TRACE(path);
    expect_message(message_of([&] { save_robot(chain, path); }), path, {"", fragment, 0});
  };
  expect((dir / "r.txt").string(), "unknown robot file type '.txt' (expected .urdf or .yaml)");
  expect((dir / "no" / "such" / "folder" / "r.yaml").string(), "cannot be written");
  std::filesystem::create_directories(dir / "taken.urdf" / "inside");
  expect((dir / "taken.urdf").string(), "cannot be written (Is a directory)");
  // A full disk: a file size limit makes the write fail (EFBIG, SIGXFSZ ignored) at the close.
  rlimit limit{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &limit), 0);
  rlimit lowered = limit;
  lowered.rlim_cur = 8;
  void (*previous)(int) = std::signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &lowered), 0);
  const std::string full = (dir / "full.yaml").string();
  const std::string message = message_of([&] { save_robot(chain, full); });
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &limit), 0);
  std::signal(SIGXFSZ, previous);
  expect_message(message, full, {"", "writing failed", 0});
  // Nothing half-written is left behind.
  EXPECT_FALSE(std::filesystem::exists(full));
  EXPECT_FALSE(std::filesystem::exists(full + ".tmp"));
}

}  // namespace
}  // namespace klimt
