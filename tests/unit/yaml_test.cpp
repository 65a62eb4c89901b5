// klimt YAML robot files: strict reading with lines, and round trips.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "io/number.hpp"
#include "klimt/model.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

using YamlTest = test::Fixture;

TEST_F(YamlTest, UnknownKeysAreErrorsWithTheirLine) {
  test::expect_error([] {
    read_yaml_robot("name: x\nlinks:\n  - name: a\n    joint: {type: revolute}\n    valeu: 0.3\nbases: [{name: a}]\n",
                    "typo.yaml");
  }, {"typo.yaml:5", "link 'a'", "unknown key 'valeu'"});
  test::expect_error([] { read_yaml_robot("name: x\nlinkz: []\n", "top.yaml"); }, {"top.yaml:2", "'linkz'"});
  test::expect_error([] { read_yaml_robot("name: x\nlinks: [{name: a, limits: {lower: abc}}]\n", "num.yaml"); },
                     {"num.yaml:2", "'lower' is 'abc'"});
  test::expect_error([] { read_yaml_robot("name: [unclosed\n", "bad.yaml"); }, {"bad.yaml:", "invalid YAML"});
  test::expect_error([] { read_yaml_robot("- just\n- a list\n", "list.yaml"); }, {"list.yaml"});
  test::expect_error([] {
    read_yaml_robot("name: x\nlinks: [{name: a, joint: {type: revolut}}]\nbases: [{name: a}]\n", "type.yaml");
  }, {"type.yaml:2", "unknown joint type 'revolut'"});
}

TEST_F(YamlTest, NumbersMayBeExpressions) {
  const Chain c = read_yaml_robot(
      "name: x\nlinks: [{name: a, joint: {type: revolute}, limits: {lower: -pi/2, upper: 2*pi}}]\nbases: [{name: a}]\n",
      "e.yaml");
  EXPECT_DOUBLE_EQ(*c.links[0].ext.limits.lower, -M_PI / 2);
  EXPECT_DOUBLE_EQ(*c.links[0].ext.limits.upper, 2 * M_PI);
}

void expect_same_fk(const Chain& a, const Chain& b) {
  const Model ma = compile(a), mb = compile(b);
  ASSERT_EQ(ma.nq, mb.nq);
  Data da(ma), db(mb);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 20; ++i) {
    Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(ma.nq, [&] { return u(rng); });
    fk(ma, da, q);
    fk(mb, db, q);
    for (size_t k = 0; k < ma.bodies.size(); ++k)
      EXPECT_LT((da.X_WB[k].matrix() - db.X_WB[mb.body_index(ma.bodies[k].name)].matrix()).norm(), 1e-12);
  }
}

TEST_F(YamlTest, RoundTripGivesAnEqualChainAndTheSameFk) {
  for (const char* file : {"assets/paper/m1.yaml", "assets/paper/m2.yaml"}) {
    SCOPED_TRACE(file);
    const Chain c = load_robot(test::source_path(file));
    const Chain back = read_yaml_robot(write_yaml_robot(c), "back.yaml");
    EXPECT_TRUE(equal(c, back));
    expect_same_fk(c, back);
  }
}

TEST_F(YamlTest, AssembliesKeepTheirMountRecordThroughAFile) {
  const Chain m1 = load_robot(test::source_path("assets/paper/m1.yaml"));
  const Chain m2 = load_robot(test::source_path("assets/paper/m2.yaml"));
  const Chain k = mount(m2, "RTCP", m1);
  const test::TempDir tmp("klimt_yaml_test");
  const std::filesystem::path dir = tmp.path();
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "k.yaml").string();
  save_robot(k, path);
  const Chain back = load_robot(path);
  EXPECT_TRUE(equal(k, back));
  expect_same_fk(k, back);
  const auto [host, guest] = separate(back, "m1");
  EXPECT_TRUE(equal(host, m2));
  EXPECT_TRUE(equal(guest, m1));
  std::filesystem::remove_all(dir);
}

TEST_F(YamlTest, RelativeMeshPathsAreRewrittenForTheOutputFolder) {
  const test::TempDir tmp("klimt_mesh_test");
  const std::filesystem::path dir = tmp.path();
  std::filesystem::create_directories(dir / "meshes");
  std::filesystem::create_directories(dir / "out");
  std::ofstream(dir / "meshes" / "part.stl") << "solid part\nendsolid part\n";
  const std::string robot = (dir / "r.yaml").string();
  std::ofstream(robot) << "name: r\nlinks: [{name: a, visual: [{mesh: meshes/part.stl}]}]\nbases: [{name: a}]\n";
  const Chain c = load_robot(robot);
  ASSERT_EQ(c.links[0].ext.visual.size(), 1u);
  EXPECT_EQ(c.links[0].ext.visual[0].mesh_path, (dir / "meshes" / "part.stl").string());
  save_robot(c, (dir / "out" / "r.yaml").string());
  const Chain back = load_robot((dir / "out" / "r.yaml").string());
  EXPECT_EQ(back.links[0].ext.visual[0].mesh_uri, "../meshes/part.stl");
  EXPECT_TRUE(equal(c, back));
  test::expect_error([&] {
    std::ofstream(robot) << "name: r\nlinks: [{name: a, visual: [{mesh: meshes/gone.stl}]}]\nbases: [{name: a}]\n";
    load_robot(robot);
  }, {"r.yaml", "link 'a'", "meshes/gone.stl", "searched"});
  std::filesystem::remove_all(dir);
}

// klimt's one number grammar (src/io/number.hpp), shared by robot, scene and program files.
TEST(NumberGrammar, DecimalsYamlSpecialsAndExpressions) {
  using detail::parse_number;
  EXPECT_EQ(parse_number("1.5"), 1.5);
  EXPECT_EQ(parse_number("-2e-3"), -2e-3);
  EXPECT_DOUBLE_EQ(*parse_number("pi/2"), M_PI / 2);
  EXPECT_DOUBLE_EQ(*parse_number("-2*pi"), -2 * M_PI);
  EXPECT_DOUBLE_EQ(*parse_number("0.5*sqrt(2)"), 0.5 * std::sqrt(2.0));
  EXPECT_EQ(parse_number(".inf"), INFINITY);
  EXPECT_EQ(parse_number("-.inf"), -INFINITY);
  EXPECT_TRUE(std::isnan(*parse_number(".nan")));
  for (const char* bad : {"", "abc", "pi/", "1,2", "2 3", "x"}) EXPECT_FALSE(parse_number(bad).has_value()) << bad;
}

TEST(NumberGrammar, ProgramsTakeExpressionsAsRobotFilesDo) {
  const Model m = compile(read_yaml_robot(R"(
name: r
links:
  - {name: a, joint: {type: revolute}, limits: {lower: -pi, upper: pi, velocity: 1, acceleration: 2}}
bases: [{name: a}]
)", "r.yaml"));
  EXPECT_DOUBLE_EQ(m.joints[0].upper, M_PI);
  const std::vector<Motion> p = read_program("- ptp: {to: [pi/3], speed: 1/4}\n", "p.yaml", m);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_DOUBLE_EQ(p[0].joints[0].second, M_PI / 3);
  EXPECT_DOUBLE_EQ(p[0].speed, 0.25);
  test::expect_error([&] { read_program("- ptp: {to: [.inf]}\n", "p.yaml", m); }, {"p.yaml:1", "expected a finite number"});
}

}  // namespace
}  // namespace klimt
