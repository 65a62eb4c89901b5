// Shared test helpers: a fixture that fails a test on any unexpected warning, and file paths.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "klimt/error.hpp"
#include "klimt/model.hpp"

namespace klimt::test {

/// Fails the test when a warning was reported that the test did not take with take_warnings().
class Fixture : public ::testing::Test {
 protected:
  void SetUp() override {
    previous_ = set_warning_handler([this](const std::string& w) { warnings_.push_back(w); });
  }
  void TearDown() override {
    set_warning_handler(previous_);
    for (const std::string& w : warnings_) ADD_FAILURE() << "unexpected warning: " << w;
  }
  /// Returns the warnings so far and forgets them (they are then expected).
  std::vector<std::string> take_warnings() {
    std::vector<std::string> w;
    w.swap(warnings_);
    return w;
  }

 private:
  std::vector<std::string> warnings_;
  WarningHandler previous_;
};

inline std::string source_path(const std::string& rel) { return std::string(KLIMT_SOURCE_DIR) + "/" + rel; }
inline std::string robot_path(const std::string& rel) { return std::string(KLIMT_SHARED_ROBOTS) + "/" + rel; }

/// Independent coordinates drawn uniformly inside each scalar joint's limits (+-pi where it has
/// none); floating joints keep their initial values.
inline Eigen::VectorXd random_configuration(const Model& m, std::mt19937& rng) {
  Eigen::VectorXd q = m.q_initial;
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    if (j.nq != 1) continue;
    std::uniform_real_distribution<double> u(std::max(j.lower, -M_PI), std::min(j.upper, M_PI));
    q[j.iq] = u(rng);
  }
  return q;
}

/// The model without its joints' damping, friction and armature: the rigid bodies alone, for
/// comparisons with peers that have none (KDL) or with the simulator's rigid multibody.
inline Model rigid(Model m) {
  for (JointInfo& j : m.joints) j.damping = j.friction = j.armature = 0;
  return m;
}

/// Checks that `fn` throws klimt::Error whose message contains every one of `parts`.
template <class F>
void expect_error(F&& fn, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "expected klimt::Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    for (const std::string& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }
}

/// A fresh folder of its own under the system's temporary folder (mkdtemp), removed with
/// everything in it when the object goes: tests that write files stay safe under `ctest -j` and
/// when two runs of the suite overlap.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "klimt") {
    std::string pattern = (std::filesystem::temp_directory_path() / (tag + "_XXXXXX")).string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed for " + pattern);
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  /// A path inside the folder.
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace klimt::test
