// No input may crash a reader: random mutations of real files (fixed seed) either load or give a
// klimt::Error that names the file. Any other exception, or a crash, fails.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "klimt/io.hpp"
#include "klimt/model.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string mutate(const std::string& text, std::mt19937& rng) {
  std::string t = text;
  std::uniform_int_distribution<int> kind(0, 5);
  std::uniform_int_distribution<size_t> pos(0, t.size() - 1);
  const char* alphabet = "{}[]:,-\"'<>/=& \n\t#!|0123456789.eanxyzE";
  std::uniform_int_distribution<int> ch(0, static_cast<int>(std::strlen(alphabet)) - 1);
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits && !t.empty(); ++e) {
    const size_t p = pos(rng) % t.size();
    switch (kind(rng)) {
      case 0: t.erase(p, 1 + rng() % 8); break;                 // delete a few bytes
      case 1: t.insert(p, 1, alphabet[ch(rng)]); break;          // insert a structural char
      case 2: t[p] = alphabet[ch(rng)]; break;                   // replace
      case 3: t.resize(p); break;                                // truncate
      case 4: t.insert(p, t.substr(pos(rng) % t.size(), 20)); break;  // duplicate a span
      default: t[p] = static_cast<char>(rng() % 256); break;     // arbitrary byte
    }
  }
  return t;
}

template <class Read>
void fuzz(const std::string& path, Read read, int rounds) {
  const std::string original = slurp(path);
  std::mt19937 rng(2024);
  set_warning_handler([](const std::string&) {});
  int loaded = 0, rejected = 0;
  for (int i = 0; i < rounds; ++i) {
    const std::string text = mutate(original, rng);
    try {
      const Chain c = read(text, path);
      compile(c);
      ++loaded;
    } catch (const Error& e) {
      ++rejected;
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "round " << i << ": not a klimt::Error: " << e.what() << "\n--- input ---\n" << text;
    }
  }
  set_warning_handler({});
  EXPECT_GT(rejected, 0);
  std::cout << path << ": " << loaded << " loaded, " << rejected << " rejected\n";
}

TEST(Robustness, MutatedYamlNeverEscapesAsAnotherException) {
  LoadOptions o;
  o.check_meshes = false;
  fuzz(test::source_path("assets/paper/m1.yaml"),
       [&](const std::string& t, const std::string& s) { return read_yaml_robot(t, s, o); }, 1500);
  fuzz(test::source_path("assets/robots/ur5_dh.yaml"),
       [&](const std::string& t, const std::string& s) { return read_yaml_robot(t, s, o); }, 1000);
}

TEST(Robustness, MutatedUrdfNeverEscapesAsAnotherException) {
  LoadOptions o;
  o.check_meshes = false;
  fuzz(test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf"),
       [&](const std::string& t, const std::string& s) { return read_urdf(t, s, o); }, 1000);
}

}  // namespace
}  // namespace klimt
