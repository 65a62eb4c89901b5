// URDF reading and writing, and mesh resolution (src/io/urdf_read.cpp, urdf_write.cpp,
// resources.cpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "klimt/chain.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/model.hpp"

namespace {

namespace fs = std::filesystem;
using klimt::Chain;
using klimt::JointType;

/// Collects warnings while alive; restores the previous handler afterwards.
class Warnings {
 public:
  Warnings()
      : previous_(klimt::set_warning_handler([this](const std::string& m) { list.push_back(m); })) {
  }
  ~Warnings() { klimt::set_warning_handler(previous_); }
  bool any_contains(const std::string& a, const std::string& b = "") const {
    for (const std::string& m : list)
      if (m.find(a) != std::string::npos && m.find(b) != std::string::npos) return true;
    return false;
  }
  std::vector<std::string> list;

 private:
  klimt::WarningHandler previous_;
};

/// A fresh folder under the system's temporary folder, removed at the end.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path =
        fs::temp_directory_path() / ("klimt_urdf_test_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path file(const std::string& relative,
                const std::string& content = "solid x\nendsolid x\n") const {
    const fs::path p = path / relative;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << content;
    return p;
  }
  fs::path path;
};

/// The message of the klimt::Error that `f` throws ("" when it throws none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const klimt::Error& e) {
    return e.what();
  }
  return "";
}

/// `text` with the first `from` replaced by `to` (which must be there).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::string::size_type at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

/// 1-based line of the first occurrence of `what` in `text`.
int line_of(const std::string& text, const std::string& what) {
  const std::string::size_type at = text.find(what);
  return at == std::string::npos
             ? -1
             : 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

const std::string kLimit = "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>";

#define EXPECT_HAS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

// A two-link arm. Line numbers matter: the <link name="upper"> element is on line 9.
const char* kArm = R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base_link">
    <visual>
      <geometry><box size="0.2 0.2 0.1"/></geometry>
      <material name="steel"/>
    </visual>
  </link>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.1" ixy="0.01" ixz="0.02" iyy="0.2" iyz="0.03" izz="0.3"/>
    </inertial>
    <visual name="tube">
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.5"/></geometry>
      <material name="orange"><color rgba="1 0.5 0 1"/></material>
    </visual>
    <collision><geometry><sphere radius="0.07"/></geometry></collision>
    <collision><geometry><box size="0.1 0.1 0.5"/></geometry></collision>
  </link>
  <link name="slider">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0 0.5"/>
    <parent link="base_link"/>
    <child link="upper"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="2" effort="40" velocity="3"/>
  </joint>
  <joint name="slider" type="prismatic">
    <origin xyz="0 0 0.5" rpy="0.1 0.2 0.3"/>
    <parent link="upper"/>
    <child link="slider"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.3" effort="100" velocity="0.5"/>
  </joint>
  <material name="steel"><color rgba="0.6 0.6 0.65 1"/></material>
</robot>
)";

// finger2 follows finger1 (URDF <mimic>).
const char* kGripper = R"(<robot name="gripper">
  <link name="palm"/>
  <link name="finger1_link">
    <inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <link name="finger2_link">
    <inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="finger1" type="prismatic">
    <parent link="palm"/><child link="finger1_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <joint name="finger2" type="prismatic">
    <parent link="palm"/><child link="finger2_link"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="finger1" multiplier="-1" offset="0.01"/>
  </joint>
</robot>
)";

const char* kInertia =
    R"(<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>)";

/// A robot of links a, b, c on revolute joints ja, jb, jc (a chain root -> a -> b -> c), each
/// joint with the extra XML given.
std::string three_joints(const std::string& ja, const std::string& jb, const std::string& jc) {
  std::string s = "<robot name=\"three\">\n  <link name=\"root\"/>\n";
  for (const char* l : {"a", "b", "c"})
    s += std::string("  <link name=\"") + l + "\">" + kInertia + "</link>\n";
  const char* parents[] = {"root", "a", "b"};
  const char* children[] = {"a", "b", "c"};
  const std::string extra[] = {ja, jb, jc};
  for (int i = 0; i < 3; ++i) {
    s += std::string("  <joint name=\"j") + children[i] + "\" type=\"revolute\">\n" +
         "    <parent link=\"" + parents[i] + "\"/><child link=\"" + children[i] + "\"/>\n" +
         "    " + kLimit + "\n    " + extra[i] + "\n  </joint>\n";
  }
  return s + "</robot>\n";
}

// ---- Reading ------------------------------------------------------------------------------

TEST(Urdf, ReadsTwoLinkArm) {
  Warnings warnings;
  const Chain c = klimt::read_urdf(kArm, "arm.urdf");
  EXPECT_TRUE(warnings.list.empty()) << warnings.list.front();

  EXPECT_EQ(c.name, "arm");
  EXPECT_EQ(c.source, "arm.urdf");
  ASSERT_EQ(c.links.size(), 3u);
  EXPECT_EQ(c.links[0].name, "base_link");
  EXPECT_EQ(c.links[1].name, "upper");
  EXPECT_EQ(c.links[2].name, "slider");
  EXPECT_EQ(c.links[1].line, 9);
  ASSERT_EQ(c.bases.size(), 1u);
  EXPECT_EQ(c.bases[0].name, "base_link");
  EXPECT_TRUE(c.bases[0].attribute.transform().isApprox(Eigen::Isometry3d::Identity()));

  const klimt::Link& base = c.links[0];
  EXPECT_EQ(base.joint.type, JointType::Fixed);
  EXPECT_FALSE(base.ext.inertial.has_value());  // the root: a massless frame, no warning
  ASSERT_EQ(base.successors.size(), 1u);
  EXPECT_EQ(base.successors[0].name, "upper");
  klimt::Origin shoulder;
  shoulder.xyz = {0, 0, 0.1};
  shoulder.rpy = {0, 0, 0.5};
  EXPECT_TRUE(base.successors[0].attribute.transform().isApprox(shoulder.transform(), 1e-15));
  ASSERT_EQ(base.successors[0].attribute.steps.size(), 1u);
  EXPECT_EQ(base.successors[0].attribute.steps[0].origin.rpy.z(), 0.5);  // exactly as written

  const klimt::Link& upper = c.links[1];
  EXPECT_EQ(upper.joint.type, JointType::Revolute);
  EXPECT_EQ(upper.joint_name(), "shoulder");
  EXPECT_EQ(upper.joint.axis, Eigen::Vector3d(0, 1, 0));
  EXPECT_EQ(upper.value, 0);
  EXPECT_EQ(upper.ext.limits.lower, -1.5);
  EXPECT_EQ(upper.ext.limits.upper, 2.0);
  EXPECT_EQ(upper.ext.limits.effort, 40.0);
  EXPECT_EQ(upper.ext.limits.velocity, 3.0);
  EXPECT_FALSE(upper.ext.limits.acceleration.has_value());
  ASSERT_TRUE(upper.ext.inertial.has_value());
  EXPECT_EQ(upper.ext.inertial->mass, 2.0);
  EXPECT_EQ(upper.ext.inertial->origin.xyz, Eigen::Vector3d(0, 0, 0.25));
  const std::array<double, 6> inertia{0.1, 0.2, 0.3, 0.01, 0.02, 0.03};  // ixx iyy izz ixy ixz iyz
  EXPECT_EQ(upper.ext.inertial->inertia, inertia);
  ASSERT_EQ(upper.successors.size(), 1u);
  EXPECT_EQ(upper.successors[0].name, "slider");

  ASSERT_EQ(upper.ext.visual.size(), 1u);
  const klimt::Geometry& tube = upper.ext.visual[0];
  EXPECT_EQ(tube.kind, klimt::Geometry::Kind::Cylinder);
  EXPECT_EQ(tube.name, "tube");
  EXPECT_EQ(tube.radius, 0.05);
  EXPECT_EQ(tube.length, 0.5);
  EXPECT_EQ(tube.origin.xyz, Eigen::Vector3d(0, 0, 0.25));
  EXPECT_EQ(tube.material, "orange");
  ASSERT_TRUE(tube.color.has_value());
  EXPECT_EQ(*tube.color, Eigen::Vector4d(1, 0.5, 0, 1));
  ASSERT_EQ(upper.ext.collision.size(), 2u);
  EXPECT_EQ(upper.ext.collision[0].kind, klimt::Geometry::Kind::Sphere);
  EXPECT_EQ(upper.ext.collision[0].radius, 0.07);
  EXPECT_EQ(upper.ext.collision[1].kind, klimt::Geometry::Kind::Box);
  EXPECT_EQ(upper.ext.collision[1].size, Eigen::Vector3d(0.1, 0.1, 0.5));

  // A material defined at robot level (after its use) and referenced by name.
  ASSERT_EQ(base.ext.visual.size(), 1u);
  EXPECT_EQ(base.ext.visual[0].material, "steel");
  ASSERT_TRUE(base.ext.visual[0].color.has_value());
  EXPECT_EQ(*base.ext.visual[0].color, Eigen::Vector4d(0.6, 0.6, 0.65, 1));

  // The joint named like its link keeps the name (joint_name() falls back to the link's).
  const klimt::Link& slider = c.links[2];
  EXPECT_EQ(slider.joint.type, JointType::Prismatic);
  EXPECT_EQ(slider.joint_name(), "slider");
  EXPECT_EQ(slider.ext.limits.lower, 0.0);
  EXPECT_EQ(slider.ext.limits.upper, 0.3);
  EXPECT_EQ(c.find_joint("shoulder"), &c.links[1]);

  const klimt::Model m = klimt::compile(c);
  EXPECT_EQ(m.nv, 2);
}

TEST(Urdf, JointWithoutAxisTurnsAboutX) {
  const Chain c = klimt::read_urdf(three_joints("", "<axis xyz=\"0 0 1\"/>", ""), "three.urdf");
  EXPECT_EQ(c.find_link("a")->joint.axis, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(c.find_link("b")->joint.axis, Eigen::Vector3d(0, 0, 1));
}

TEST(Urdf, MimicBecomesDependency) {
  Warnings warnings;
  const Chain c = klimt::read_urdf(kGripper, "gripper.urdf");
  EXPECT_TRUE(warnings.list.empty());
  const klimt::Link* f2 = c.find_link("finger2_link");
  ASSERT_NE(f2, nullptr);
  ASSERT_EQ(f2->depends.on, std::vector<std::string>{"finger1_link"});  // the link, not the joint
  EXPECT_TRUE(f2->depends.is_linear_form());
  EXPECT_EQ(f2->depends.multiplier, -1.0);
  EXPECT_EQ(f2->depends.offset, 0.01);
  EXPECT_TRUE(c.find_link("finger1_link")->depends.empty());

  const klimt::Model m = klimt::compile(c);
  EXPECT_EQ(m.nv, 1);
  EXPECT_EQ(m.couplings.size(), 1u);
}

TEST(Urdf, MimicWithoutMultiplierDefaultsToOne) {
  const Chain c = klimt::read_urdf(three_joints("", "<mimic joint=\"ja\"/>", ""), "three.urdf");
  const klimt::Link* b = c.find_link("b");
  ASSERT_EQ(b->depends.on, std::vector<std::string>{"a"});
  EXPECT_EQ(b->depends.multiplier, 1.0);
  EXPECT_EQ(b->depends.offset, 0.0);
}

TEST(Urdf, MimicOfUnknownJointIsAnError) {
  const std::string text = three_joints("", "", "<mimic joint=\"jbb\" multiplier=\"2\"/>");
  const std::string message = error_of([&] { klimt::read_urdf(text, "three.urdf"); });
  EXPECT_HAS(message, "three.urdf:" + std::to_string(line_of(text, "jbb")) + ":");
  EXPECT_HAS(message, "'jc'");
  EXPECT_HAS(message, "unknown joint 'jbb'");
}

TEST(Urdf, MimicCycleIsAnError) {
  const std::string text = three_joints("", "<mimic joint=\"jc\"/>", "<mimic joint=\"jb\"/>");
  const std::string message = error_of([&] { klimt::read_urdf(text, "three.urdf"); });
  EXPECT_HAS(message, "three.urdf");
  EXPECT_HAS(message, "cycle");
  EXPECT_HAS(message, "jb");
  EXPECT_HAS(message, "jc");
  const std::string self = error_of(
      [&] { klimt::read_urdf(three_joints("<mimic joint=\"ja\"/>", "", ""), "three.urdf"); });
  EXPECT_HAS(self, "cycle");
}

TEST(Urdf, DegenerateLimitsMeanNotGiven) {
  // ja: 0/0 with effort and velocity 0. jb: a <limit> without lower/upper (minitaur's knees).
  std::string text = replaced(three_joints("", "", ""), kLimit,
                              "<limit lower=\"0\" upper=\"0\" effort=\"0\" velocity=\"0\"/>");
  text = replaced(text, kLimit, "<limit effort=\"5\" velocity=\"6\"/>");
  Warnings warnings;
  const Chain c = klimt::read_urdf(text, "three.urdf");
  const klimt::Limits& a = c.find_link("a")->ext.limits;
  EXPECT_FALSE(a.lower || a.upper || a.effort || a.velocity);
  const klimt::Limits& b = c.find_link("b")->ext.limits;
  EXPECT_FALSE(b.lower || b.upper);
  EXPECT_EQ(b.effort, 5.0);
  EXPECT_EQ(b.velocity, 6.0);
  const klimt::Limits& cl = c.find_link("c")->ext.limits;
  EXPECT_EQ(cl.lower, -1.0);
  EXPECT_EQ(cl.upper, 1.0);

  EXPECT_TRUE(warnings.any_contains("three.urdf: joint 'ja'", "lower == upper"));
  EXPECT_TRUE(warnings.any_contains("joint 'ja'", "effort 0"));
  EXPECT_TRUE(warnings.any_contains("joint 'ja'", "velocity 0"));
  EXPECT_TRUE(warnings.any_contains("three.urdf: joint 'jb'", "without lower/upper"));
  EXPECT_FALSE(warnings.any_contains("joint 'jc'"));
}

TEST(Urdf, ContinuousJointsHaveNoPositionLimits) {
  const std::string text =
      replaced(three_joints("", "", ""), "type=\"revolute\"", "type=\"continuous\"");
  Warnings warnings;
  const Chain c = klimt::read_urdf(text, "three.urdf");
  const klimt::Link* a = c.find_link("a");
  EXPECT_EQ(a->joint.type, JointType::Continuous);
  EXPECT_FALSE(a->ext.limits.lower || a->ext.limits.upper);
  EXPECT_EQ(a->ext.limits.velocity, 1.0);
  EXPECT_TRUE(warnings.list.empty());
}

TEST(Urdf, LowerAboveUpperIsAnError) {
  const std::string text =
      replaced(three_joints("", "", ""), "lower=\"-1\" upper=\"1\"", "lower=\"2\" upper=\"1\"");
  const std::string message = error_of([&] { klimt::read_urdf(text, "three.urdf"); });
  EXPECT_HAS(message, "three.urdf:");
  EXPECT_HAS(message, "'ja'");
  EXPECT_HAS(message, "2");
  EXPECT_HAS(message, "1");
}

TEST(Urdf, PlanarJointIsAnError) {
  const std::string text =
      replaced(three_joints("", "", ""), "type=\"revolute\"", "type=\"planar\"");
  const std::string message = error_of([&] { klimt::read_urdf(text, "three.urdf"); });
  EXPECT_HAS(message, "'ja'");
  EXPECT_HAS(message, "planar");
}

TEST(Urdf, MissingInertialGetsTheDefault) {
  const char* text = R"(<robot name="r">
  <link name="root"/>
  <link name="moving"/>
  <link name="tool"/>
  <joint name="j" type="revolute">
    <parent link="root"/><child link="moving"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="tool_joint" type="fixed"><parent link="moving"/><child link="tool"/></joint>
</robot>)";
  Warnings warnings;
  const Chain c = klimt::read_urdf(text, "r.urdf");
  const klimt::Link* moving = c.find_link("moving");
  ASSERT_TRUE(moving->ext.inertial.has_value());
  EXPECT_EQ(moving->ext.inertial->mass, 0.01);
  EXPECT_TRUE(moving->ext.inertial->origin.xyz.isZero(0));
  const double i = 0.4 * 0.01 * 0.01 * 0.01;  // 2/5 m r^2, r = 0.01 m
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(moving->ext.inertial->inertia[k], i);
  for (int k = 3; k < 6; ++k) EXPECT_EQ(moving->ext.inertial->inertia[k], 0.0);
  // Frames on fixed joints and the root stay massless, without a warning.
  EXPECT_FALSE(c.find_link("tool")->ext.inertial.has_value());
  EXPECT_FALSE(c.find_link("root")->ext.inertial.has_value());
  ASSERT_EQ(warnings.list.size(), 1u);
  EXPECT_EQ(warnings.list[0], "r.urdf: link 'moving': no <inertial>, using the default 0.01 kg");
}

TEST(Urdf, MissingInertialSpreadsTheDefaultOverTheGeometry) {
  // A finger: a 1 x 4 x 10 cm box 5 cm out along z, and a 1 cm sphere beside it (the bounds of
  // both, x and y at least 2 cm).
  const char* text = R"(<robot name="r">
  <link name="root"/>
  <link name="finger">
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.01 0.04 0.1"/></geometry></collision>
    <collision><origin xyz="0 0.02 0.1"/><geometry><sphere radius="0.005"/></geometry></collision>
  </link>
  <joint name="j" type="revolute">
    <parent link="root"/><child link="finger"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>)";
  Warnings warnings;
  const Chain c = klimt::read_urdf(text, "r.urdf");
  const klimt::Inertial& in = *c.find_link("finger")->ext.inertial;
  EXPECT_EQ(in.mass, 0.01);
  // Bounds x [-0.005, 0.005] -> 0.02 (the least side), y [-0.02, 0.025], z [0, 0.105].
  EXPECT_LT((in.origin.xyz - Eigen::Vector3d(0, 0.0025, 0.0525)).norm(), 1e-12);
  const double a = 0.02, b = 0.045, h = 0.105;
  EXPECT_NEAR(in.inertia[0], 0.01 * (b * b + h * h) / 12, 1e-15);
  EXPECT_NEAR(in.inertia[1], 0.01 * (a * a + h * h) / 12, 1e-15);
  EXPECT_NEAR(in.inertia[2], 0.01 * (a * a + b * b) / 12, 1e-15);
  EXPECT_TRUE(warnings.any_contains("'finger'", "no <inertial>"));
}

TEST(Urdf, NegativeMassIsAnError) {
  const std::string text =
      replaced(three_joints("", "", ""), "<mass value=\"1\"/>", "<mass value=\"-1\"/>");
  const std::string message = error_of([&] { klimt::read_urdf(text, "three.urdf"); });
  EXPECT_HAS(message, "three.urdf:");
  EXPECT_HAS(message, "'a'");
  EXPECT_HAS(message, "negative mass");
}

TEST(Urdf, BrokenFilesNameTheSource) {
  const std::string arm(kArm);
  const std::string truncated = arm.substr(0, arm.size() / 2);
  std::string message = error_of([&] { klimt::read_urdf(truncated, "cut.urdf"); });
  EXPECT_EQ(message.rfind("cut.urdf", 0), 0u) << message;
  EXPECT_HAS(message, "invalid URDF");

  // An unclosed element in the middle: TinyXML names the line.
  message = error_of(
      [&] { klimt::read_urdf("<robot name=\"r\">\n<link name=\"a\">\n</robot>\n", "open.urdf"); });
  EXPECT_HAS(message, "open.urdf:3: invalid URDF");

  message = error_of([&] { klimt::read_urdf("", "empty.urdf"); });
  EXPECT_HAS(message, "empty.urdf: invalid URDF");
  message = error_of([&] { klimt::read_urdf(" \n\t\n", "blank.urdf"); });
  EXPECT_HAS(message, "blank.urdf: invalid URDF");

  const std::string png("\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\x01\0", 20);
  message = error_of([&] { klimt::read_urdf(png, "image.urdf"); });
  EXPECT_HAS(message, "image.urdf: invalid URDF");
  message = error_of([&] { klimt::read_urdf("\x01\x02\xff\xfe junk \x7f", "junk.urdf"); });
  EXPECT_HAS(message, "junk.urdf");
  message = error_of([&] { klimt::read_urdf("<robot/>", "noname.urdf"); });
  EXPECT_HAS(message, "noname.urdf: invalid URDF");
  message = error_of([&] { klimt::read_urdf("<model name=\"x\"/>", "other.urdf"); });
  EXPECT_HAS(message, "other.urdf: invalid URDF");
}

TEST(Urdf, UrdfdomMessagesBecomeTheErrorAndAreNotPrinted) {
  const std::string text = replaced(three_joints("", "", ""), kLimit, "");
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  const std::string message = error_of([&] { klimt::read_urdf(text, "three.urdf"); });
  const std::string err = testing::internal::GetCapturedStderr();
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_HAS(message, "three.urdf: invalid URDF: ");
  EXPECT_HAS(message, "ja");
  EXPECT_HAS(message, "limits");
  EXPECT_EQ(err, "");
  EXPECT_EQ(out, "");

  // Two links without a joint between them: two roots.
  const std::string roots = error_of([] {
    klimt::read_urdf("<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/></robot>",
                     "roots.urdf");
  });
  EXPECT_HAS(roots, "roots.urdf: invalid URDF");
}

// ---- Meshes -------------------------------------------------------------------------------

std::string robot_with_mesh(const std::string& filename, const std::string& scale = "") {
  return "<robot name=\"m\"><link name=\"body\"><visual><geometry><mesh filename=\"" + filename +
         "\"" + (scale.empty() ? "" : " scale=\"" + scale + "\"") +
         "/></geometry></visual></link></robot>";
}

TEST(Urdf, ResolvesMeshReferences) {
  TempDir dir("resolve");
  const fs::path part = dir.file("ws/mypkg/meshes/part.stl");
  const fs::path local = dir.file("ws/mypkg/urdf/local.stl");
  const fs::path robot = dir.path / "ws/mypkg/urdf/robot.urdf";  // need not exist
  const klimt::LoadOptions options;

  // package://: found above the robot file, as <ancestor>/mypkg/... and as <mypkg>/...
  Chain c =
      klimt::read_urdf(robot_with_mesh("package://mypkg/meshes/part.stl", "0.001 0.001 -0.001"),
                       robot.string(), options);
  const klimt::Geometry& g = c.links[0].ext.visual[0];
  EXPECT_EQ(g.kind, klimt::Geometry::Kind::Mesh);
  EXPECT_EQ(g.mesh_uri, "package://mypkg/meshes/part.stl");
  EXPECT_EQ(g.mesh_path, part.string());
  EXPECT_EQ(g.scale, Eigen::Vector3d(0.001, 0.001, -0.001));

  // Relative to the robot file's folder; file://; absolute.
  EXPECT_EQ(klimt::resolve_resource("local.stl", robot.string(), options, "link 'x'"),
            local.string());
  EXPECT_EQ(klimt::resolve_resource("../meshes/part.stl", robot.string(), options, ""),
            part.string());
  EXPECT_EQ(klimt::resolve_resource("file://" + part.string(), robot.string(), options, ""),
            part.string());
  EXPECT_EQ(klimt::resolve_resource(part.string(), robot.string(), options, ""), part.string());

  // package_path comes before KLIMT_PACKAGE_PATH, which comes before the folders above.
  const fs::path first = dir.file("first/mypkg/meshes/part.stl");
  const fs::path second = dir.file("second/mypkg/meshes/part.stl");
  ::setenv(
      "KLIMT_PACKAGE_PATH",
      (dir.path / "nothing").string().append(":").append((dir.path / "second").string()).c_str(),
      1);
  EXPECT_EQ(klimt::resolve_resource("package://mypkg/meshes/part.stl", robot.string(), options, ""),
            second.string());
  klimt::LoadOptions with_path;
  with_path.package_path = {(dir.path / "first").string()};
  EXPECT_EQ(
      klimt::resolve_resource("package://mypkg/meshes/part.stl", robot.string(), with_path, ""),
      first.string());
  ::unsetenv("KLIMT_PACKAGE_PATH");

  // Directories are not mesh files.
  EXPECT_NE(error_of([&] { klimt::resolve_resource("../meshes", robot.string(), options, ""); }),
            "");
}

TEST(Urdf, MissingMeshListsTheSearchedPlaces) {
  TempDir dir("missing");
  const fs::path robot = dir.path / "ws/mypkg/urdf/robot.urdf";
  klimt::LoadOptions options;
  options.package_path = {(dir.path / "extra").string()};
  const std::string text = robot_with_mesh("package://mypkg/meshes/gone.stl");
  const std::string message = error_of([&] { klimt::read_urdf(text, robot.string(), options); });
  EXPECT_HAS(message,
             robot.string() +
                 ":1: link 'body': mesh 'package://mypkg/meshes/gone.stl' not found; searched: ");
  EXPECT_HAS(message, (dir.path / "extra/mypkg/meshes/gone.stl").string() + ", ");
  EXPECT_HAS(message, (dir.path / "ws/mypkg/urdf/mypkg/meshes/gone.stl").string());
  EXPECT_HAS(message,
             (dir.path / "ws/mypkg/meshes/gone.stl").string());  // the package folder itself
  EXPECT_HAS(message, (dir.path / "ws/mypkg/mypkg/meshes/gone.stl").string());

  const std::string relative = error_of(
      [&] { klimt::read_urdf(robot_with_mesh("meshes/gone.stl"), robot.string(), options); });
  EXPECT_HAS(relative, "searched: " + (dir.path / "ws/mypkg/urdf/meshes/gone.stl").string());

  // Without the check the reference is kept and the path left empty.
  options.check_meshes = false;
  const Chain c = klimt::read_urdf(text, robot.string(), options);
  EXPECT_EQ(c.links[0].ext.visual[0].mesh_uri, "package://mypkg/meshes/gone.stl");
  EXPECT_EQ(c.links[0].ext.visual[0].mesh_path, "");
}

// ---- Writing ------------------------------------------------------------------------------

TEST(Urdf, WriteReadRoundTripIsEqual) {
  TempDir dir("roundtrip");
  dir.file("pkg/meshes/part.stl");
  const std::string source = (dir.path / "pkg/urdf/arm.urdf").string();
  // Add a mesh, a continuous joint, a degenerate joint and a fixed tool frame.
  const std::string arm = replaced(kArm, "</robot>", R"(
  <link name="wrist"><visual><geometry><mesh filename="package://pkg/meshes/part.stl" scale="2 2 2"/></geometry></visual>
    <inertial><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="free"/>
  <link name="follower"/>
  <link name="tool"/>
  <joint name="wrist_joint" type="continuous"><parent link="slider"/><child link="wrist"/>
    <origin xyz="0.01 0.02 0.03" rpy="3.1 -1.2 2.9"/><axis xyz="0 0.6 0.8"/></joint>
  <joint name="free_joint" type="revolute"><parent link="wrist"/><child link="free"/>
    <limit lower="0" upper="0" effort="0" velocity="0"/></joint>
  <joint name="follower_joint" type="revolute"><parent link="wrist"/><child link="follower"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="shoulder" multiplier="0.5" offset="-0.25"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="wrist"/><child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 1.5707963267948966 0"/></joint>
</robot>)");
  Warnings warnings;
  const Chain a = klimt::read_urdf(arm, source);
  const std::string text = klimt::write_urdf(a);
  const Chain b = klimt::read_urdf(text, source);
  EXPECT_TRUE(klimt::equal(a, b)) << text;
  EXPECT_EQ(klimt::write_urdf(b), text);  // and the text is stable

  // In another folder, the mesh reference stays a package URI and still resolves.
  EXPECT_HAS(text, "package://pkg/meshes/part.stl");
  EXPECT_HAS(text, "<limit lower=\"0\" upper=\"0\" effort=\"0\" velocity=\"0\"/>");
  EXPECT_HAS(text, "<mimic joint=\"shoulder\" multiplier=\"0.5\" offset=\"-0.25\"/>");
  // The default inertia is written out, so reading back does not warn again.
  EXPECT_TRUE(warnings.any_contains("'follower'", "no <inertial>"));
  warnings.list.clear();
  klimt::read_urdf(text, source);
  EXPECT_FALSE(warnings.any_contains("no <inertial>"));
}

TEST(Urdf, RealRobotRoundTripIsEqual) {
  // The shared robots are required test data (tests/CMakeLists.txt): missing, this fails.
  const std::string path = std::string(KLIMT_SHARED_ROBOTS) +
                           "/robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/"
                           "robotiq_arg2f_85_model.urdf";
  ASSERT_TRUE(fs::exists(path)) << path << " missing: the shared robots are needed";
  Warnings warnings;
  const Chain a = klimt::load_robot(path);
  const Chain b = klimt::read_urdf(klimt::write_urdf(a), path);
  EXPECT_TRUE(klimt::equal(a, b));
}

/// base -(revolute j1, DH)-> l1 -(revolute j2)-> l2 with a TCP.
Chain dh_chain() {
  Chain c;
  c.name = "dh";
  klimt::Link l0;
  l0.name = "l0";
  klimt::Link l1;
  l1.name = "l1";
  l1.joint.type = JointType::Revolute;
  l1.joint.name = "j1";
  l1.ext.limits.lower = -2;
  l1.ext.limits.upper = 2;
  l1.ext.inertial = klimt::Inertial{};
  l1.ext.inertial->mass = 1;
  klimt::Link l2 = l1;
  l2.name = "l2";
  l2.joint.name = "j2";
  klimt::DhRow row;
  row.a = 0.3;
  row.alpha = 1.5707963267948966;
  row.d = 0.1;
  row.convention = klimt::DhConvention::Modified;
  l0.successors.push_back({"l1", klimt::Attribute::from_dh(row)});
  klimt::Origin o;
  o.xyz = {0.2, 0, 0};
  l1.successors.push_back({"l2", klimt::Attribute::from_origin(o)});
  klimt::Origin tcp;
  tcp.xyz = {0, 0, 0.05};
  l2.successors.push_back({"tcp", klimt::Attribute::from_origin(tcp)});
  c.links = {l0, l1, l2};
  c.bases.push_back({"l0", klimt::Attribute{}});
  c.end_effectors.push_back({"tcp", klimt::EndEffectorKind::RTCP});
  return c;
}

TEST(Urdf, WritesDhAsOriginsAndEndEffectorsAsFrames) {
  const Chain c = dh_chain();
  Warnings warnings;
  const std::string text = klimt::write_urdf(c);
  EXPECT_HAS(text, "<!-- end effector 'tcp' (RTCP)");
  EXPECT_HAS(text, "<joint name=\"tcp_joint\" type=\"fixed\">");
  const Chain back = klimt::read_urdf(text, "dh.urdf");
  ASSERT_EQ(back.links.size(), 4u);
  EXPECT_EQ(back.links[1].joint_name(), "j1");
  EXPECT_TRUE(back.links[0].successors[0].attribute.transform().isApprox(
      c.links[0].successors[0].attribute.transform(), 1e-14));
  const klimt::Link* tcp = back.find_link("tcp");
  ASSERT_NE(tcp, nullptr);
  EXPECT_EQ(tcp->joint.type, JointType::Fixed);
  EXPECT_FALSE(tcp->ext.inertial.has_value());
  EXPECT_TRUE(back.links[2].successors[0].attribute.transform().isApprox(
      c.links[2].successors[0].attribute.transform()));
}

TEST(Urdf, WritesAWorldLinkUnderAMovingRoot) {
  Chain c = dh_chain();
  c.links[0].joint.type = JointType::Revolute;
  c.links[0].joint.name = "j0";
  c.links[0].ext.limits.lower = -1;
  c.links[0].ext.limits.upper = 1;
  c.links[0].ext.inertial = c.links[1].ext.inertial;
  klimt::Origin up;
  up.xyz = {0, 0, 0.5};
  c.bases[0].attribute = klimt::Attribute::from_origin(up);
  Warnings warnings;
  const Chain back = klimt::read_urdf(klimt::write_urdf(c), "w.urdf");
  ASSERT_EQ(back.bases.size(), 1u);
  EXPECT_EQ(back.bases[0].name, "world");
  const klimt::Link* l0 = back.find_link("l0");
  ASSERT_NE(l0, nullptr);
  EXPECT_EQ(l0->joint.type, JointType::Revolute);
  EXPECT_EQ(l0->joint_name(), "j0");
  ASSERT_EQ(back.links[0].successors.size(), 1u);
  EXPECT_TRUE(back.links[0].successors[0].attribute.transform().isApprox(up.transform()));
}

TEST(Urdf, WriteRejectsWhatUrdfCannotExpress) {
  Warnings warnings;  // j1, j2 have no effort or velocity limits: read back with warnings
  Chain expression = dh_chain();
  expression.links[2].depends.on = {"l1"};
  expression.links[2].depends.fn = "sin(x)";
  std::string message = error_of([&] { klimt::write_urdf(expression); });
  EXPECT_HAS(message, "'l2'");
  EXPECT_HAS(message, "expression");

  Chain two_bases = dh_chain();
  klimt::Link other;
  other.name = "other";
  two_bases.links.push_back(other);
  two_bases.bases.push_back({"other", klimt::Attribute{}});
  message = error_of([&] { klimt::write_urdf(two_bases); });
  EXPECT_HAS(message, "URDF needs one root");

  Chain closed = dh_chain();
  closed.links[0].successors.push_back({"l2", klimt::Attribute{}});
  message = error_of([&] { klimt::write_urdf(closed); });
  EXPECT_HAS(message, "'l2'");
  EXPECT_HAS(message, "attached twice");

  Chain linear = dh_chain();
  linear.links[2].depends.on = {"l1"};
  linear.links[2].depends.multiplier = 2;
  const Chain back = klimt::read_urdf(klimt::write_urdf(linear), "linear.urdf");
  EXPECT_EQ(back.find_link("l2")->depends.on, std::vector<std::string>{"l1"});
  EXPECT_EQ(back.find_link("l2")->depends.multiplier, 2.0);
}

}  // namespace
