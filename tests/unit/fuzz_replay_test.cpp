// Replays every input in tests/fuzz/regressions/TARGET/ through the entry point of the fuzz
// target that found it (tests/fuzz/targets.cpp, the same code the libFuzzer programs run): each
// must return or throw klimt::Error, within a time bound. Another exception fails the test; a
// crash or a hang (the watchdog aborts after 60 s, naming the input) fails the test program.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "fuzz/targets.hpp"
#include "klimt/error.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;

namespace klimt {
namespace {

const fs::path kRegressions = fs::path(KLIMT_SOURCE_DIR) / "tests/fuzz/regressions";

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Aborts the process when one input runs longer than the bound: a hang must not pass as a slow test.
class Watchdog {
 public:
  explicit Watchdog(std::string what) : what_(std::move(what)), thread_([this] { watch(); }) {}
  ~Watchdog() {
    {
      std::lock_guard<std::mutex> l(m_);
      done_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }

 private:
  void watch() {
    std::unique_lock<std::mutex> l(m_);
    if (!cv_.wait_for(l, std::chrono::seconds(60), [this] { return done_; })) {
      std::fprintf(stderr, "fuzz replay: %s still running after 60 s (a hang)\n", what_.c_str());
      std::abort();
    }
  }
  std::string what_;
  std::mutex m_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

TEST(FuzzReplay, EveryFolderIsATarget) {
  std::set<std::string> names;
  for (const fuzz::Target& t : fuzz::targets()) names.insert(t.name);
  ASSERT_TRUE(fs::is_directory(kRegressions)) << kRegressions;
  for (const auto& e : fs::directory_iterator(kRegressions))
    EXPECT_TRUE(e.is_directory() && names.count(e.path().filename().string()))
        << e.path() << " is not the folder of a fuzz target";
}

// The harness itself: each target's fixed parts (the program target's robot, the sweep target's
// base scene) are valid, so that a valid input gets through; a target that refused everything
// would fuzz nothing.
TEST(FuzzReplay, EveryTargetAcceptsAValidInput) {
  set_warning_handler([](const std::string&) {});
  EXPECT_NO_THROW(fuzz::urdf(R"(<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute">
    <parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)"));
  EXPECT_NO_THROW(fuzz::yaml_robot("name: r\nlinks: [{name: a, joint: {type: revolute}}]\nbases: [{name: a}]\n"));
  EXPECT_NO_THROW(fuzz::scene(
      "robots:\n  - {name: bot, model: bot.yaml, base: {xyz: [0, 0, 0]}}\nprogram:\n  - ptp: {robot: bot, to: [0.1]}\n"));
  EXPECT_NO_THROW(fuzz::program("- ptp: {to: [0.2, 0.1, 0.01]}\n- grip: {joint: right, close: 0.01}\n- wait: 0.1\n"));
  EXPECT_NO_THROW(fuzz::expression("-x1 + 0*right"));
  const std::string stl = std::string(1, '\0') + "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
  EXPECT_NO_THROW(fuzz::mesh(stl));
  EXPECT_NO_THROW(fuzz::sweep("scene: scene.yaml\nvary:\n  - {path: simulation.omega, values: [40, 60]}\n"));
  EXPECT_NO_THROW(fuzz::cad(std::string(1, '\1') +
                            "#Inventor V2.1 ascii\nSeparator { Coordinate3 { point [0 0 0, 1 0 0, 0 1 0] }\n"
                            "  IndexedFaceSet { coordIndex [0, 1, 2, -1] } }\n"));
  set_warning_handler({});
}

TEST(FuzzReplay, RegressionInputsReturnOrThrowKlimtErrors) {
  set_warning_handler([](const std::string&) {});
  int replayed = 0;
  for (const fuzz::Target& t : fuzz::targets()) {
    const fs::path dir = kRegressions / t.name;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      if (!e.is_regular_file()) continue;
      const std::string what = std::string(t.name) + "/" + e.path().filename().string();
      const std::string input = slurp(e.path());
      const auto start = std::chrono::steady_clock::now();
      {
        Watchdog dog(what);
        try {
          t.run(input);
        } catch (const Error&) {
          // refused with klimt's message: fine
        } catch (const std::exception& ex) {
          ADD_FAILURE() << what << ": not a klimt::Error: " << ex.what();
        }
      }
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      EXPECT_LT(s, 10.0) << what << " took " << s << " s";
      ++replayed;
    }
  }
  set_warning_handler({});
  EXPECT_GT(replayed, 0) << "no regression inputs under " << kRegressions;
}

}  // namespace
}  // namespace klimt
