// Sweep files: the base scene, what varies, the metrics and the ranking, read strictly and
// checked completely (every value read back by the scene's or robot file's own reader, every
// variant built once) before anything is written.
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/yaml_util.hpp"
#include "klimt/library.hpp"
#include "klimt/error.hpp"
#include "klimt/scene.hpp"
#include "klimt/sweep.hpp"
#include "sweep/internal.hpp"

namespace klimt::sweep {

namespace fs = std::filesystem;

namespace {

std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string flow_text(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

std::string pad(int i, int width) {
  std::string s = std::to_string(i);
  return std::string(s.size() < static_cast<size_t>(width) ? width - s.size() : 0, '0') + s;
}

// splitmix64: a fixed generator, so that a seed gives the same samples on every machine.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
double uniform(std::uint64_t seed, int sample, int axis) {
  const std::uint64_t h = mix(mix(mix(seed) ^ static_cast<std::uint64_t>(sample)) ^ (static_cast<std::uint64_t>(axis) << 32));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

class SweepReader {
 public:
  SweepReader(const std::string& source, const LoadOptions& load) : source_(source), load_(load) {}

  Sweep read(const std::string& text) {
    const YAML::Node root = klimt::detail::load_yaml(text, source_);
    if (!root.IsMap()) fail(root, "a sweep file is a map with scene, vary, metrics and rank");
    keys(root, "sweep", {"name", "scene", "mode", "samples", "seed", "vary", "metrics", "rank"});
    Sweep s;
    s.source = source_;
    s.text = text;
    s.name = root["name"] ? str(root["name"], "name") : fs::path(source_).stem().string();
    if (s.name.find('/') != std::string::npos || s.name == "." || s.name == "..")
      fail(root["name"] ? root["name"] : root, "the sweep's name '" + s.name + "' cannot name a folder");
    if (!root["scene"]) fail(root, "a sweep needs 'scene': the scene file it varies (relative to the sweep file)");
    s.scene = resolve(str(root["scene"], "scene"));
    // The error_code forms throughout: a path the system refuses (a name over 255 bytes, found by
    // tests/fuzz/fuzz_sweep) is a file that does not exist, not a std::filesystem exception.
    std::error_code ec;
    if (!fs::is_regular_file(s.scene, ec)) fail(root["scene"], "scene '" + s.scene + "' does not exist");
    read_scene(s.scene);  // the base scene itself must be valid; its own message names its line

    mode(root, s);
    if (!root["vary"] || !root["vary"].IsSequence() || root["vary"].size() == 0)
      fail(root["vary"] ? root["vary"] : root, "a sweep needs 'vary': a non-empty list of {path, values} or {robot, model}");
    for (const YAML::Node& a : root["vary"]) s.axes.push_back(axis(a, s));
    vary_node_ = root["vary"];

    metrics(root, s);
    if (root["rank"]) rank(root["rank"], s);
    expand(s);
    check(s);
    return s;
  }

 private:
  std::string source_;
  LoadOptions load_;
  YAML::Node vary_node_;
  // Per axis: the range of a random axis (no list of values).
  std::vector<std::optional<std::pair<double, double>>> ranges_;

  std::string where(const YAML::Node& n) const { return klimt::detail::yaml_where(source_, n); }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& what) const { throw Error(where(n) + ": " + what); }
  void keys(const YAML::Node& n, const std::string& what, std::initializer_list<const char*> allowed) const {
    if (!n.IsMap()) fail(n, what + ": expected a map");
    if (const auto unknown = klimt::detail::unknown_key(n, allowed)) fail(unknown->first, what + ": " + unknown->second);
  }
  std::string str(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar() || n.Scalar().empty()) fail(n, what + " must be a (non-empty) text");
    return n.Scalar();
  }
  double num(const YAML::Node& n, const std::string& what) const { return klimt::detail::yaml_number(n, source_, what); }
  int whole(const YAML::Node& n, const std::string& what, int lo, int hi) const {
    const double v = num(n, what);
    if (v != std::floor(v) || v < lo || v > hi)
      fail(n, what + " must be a whole number from " + std::to_string(lo) + " to " + std::to_string(hi));
    return static_cast<int>(v);
  }
  std::string resolve(const std::string& p) const {
    if (library::is_reference(p)) return library::path_of(p);  // a catalogue entry's file
    fs::path path(p);
    if (path.is_relative()) path = fs::path(source_).parent_path() / path;
    return path.lexically_normal().string();
  }

  void mode(const YAML::Node& root, Sweep& s) const {
    const std::string m = root["mode"] ? str(root["mode"], "mode") : "grid";
    if (m == "grid") s.mode = Mode::Grid;
    else if (m == "zip") s.mode = Mode::Zip;
    else if (m == "random") s.mode = Mode::Random;
    else fail(root["mode"], "mode '" + m + "': expected grid, zip or random");
    if (s.mode == Mode::Random) {
      if (!root["samples"]) fail(root["mode"], "mode random needs 'samples' (how many variants to draw)");
      s.samples = whole(root["samples"], "samples", 1, 100000);
      if (root["seed"]) {
        const double v = num(root["seed"], "seed");
        if (v != std::floor(v) || v < 0 || v > 9007199254740992.0) fail(root["seed"], "seed must be a whole number >= 0");
        s.seed = static_cast<std::uint64_t>(v);
      }
    } else {
      if (root["samples"]) fail(root["samples"], "'samples' is for mode: random");
      if (root["seed"]) fail(root["seed"], "'seed' is for mode: random");
    }
  }

  Axis axis(const YAML::Node& n, const Sweep& s) {
    keys(n, "vary entry", {"path", "robot", "values", "range", "steps", "model"});
    Axis a;
    a.where = where(n);
    const Scene base = read_scene(s.scene);
    if (n["robot"]) {
      a.robot = str(n["robot"], "robot");
      if (!base.find_robot(a.robot)) {
        std::string names;
        for (const SceneRobot& r : base.robots) names += (names.empty() ? "" : ", ") + r.name;
        fail(n["robot"], "no robot named '" + a.robot + "' in scene " + s.scene + " (its robots: " + names + ")");
      }
    }
    ranges_.emplace_back();
    if (n["model"]) {
      if (a.robot.empty()) fail(n, "a model swap names its robot: {robot: NAME, model: [FILE, ...]}");
      if (n["path"] || n["values"] || n["range"]) fail(n, "a model swap has 'model' (a list of files) and no path, values or range");
      const YAML::Node& m = n["model"];
      if (!m.IsSequence()) fail(m, "model: a list of robot files (relative to the sweep file)");
      if (m.size() == 0) fail(m, "model: the list is empty, so the sweep has no variants");
      for (const YAML::Node& f : m) {
        const std::string file = str(f, "model file");
        const std::string path = resolve(file);
        std::error_code ec;
        if (!fs::is_regular_file(path, ec)) fail(f, "model file '" + path + "' does not exist");
        try {
          compile(load_robot(path, load_));
        } catch (const Error& e) {
          fail(f, "model file '" + path + "': " + e.what());
        }
        a.values.push_back(file);
        a.value_where.push_back(where(f));
      }
      a.label = a.robot + ":model";
      return a;
    }
    if (!n["path"]) fail(n, "vary entry: needs 'path' (a key of the scene, or with 'robot' of its model file) or 'model'");
    a.path = str(n["path"], "path");
    try {
      parse_path(a.path);
    } catch (const Error& e) {
      fail(n["path"], e.what());
    }
    a.label = a.robot.empty() ? a.path : a.robot + ":" + a.path;
    if (n["values"] && n["range"]) fail(n, "give 'values' or 'range', not both");
    if (n["values"]) {
      if (n["steps"]) fail(n["steps"], "'steps' goes with 'range'");
      const YAML::Node& v = n["values"];
      if (!v.IsSequence()) fail(v, "values: a list, e.g. [0.1, 0.5, 1.0]");
      if (v.size() == 0) fail(v, "values: the list is empty, so the sweep has no variants");
      for (const YAML::Node& x : v) {
        a.values.push_back(flow_text(x));
        a.value_where.push_back(where(x));
      }
      return a;
    }
    if (!n["range"]) fail(n, "vary entry '" + a.path + "': needs 'values' (a list) or 'range' ([LOW, HIGH])");
    const YAML::Node& r = n["range"];
    if (!r.IsSequence() || r.size() != 2) fail(r, "range: [LOW, HIGH]");
    const double lo = num(r[0], "range low"), hi = num(r[1], "range high");
    if (!(hi > lo)) fail(r, "range: HIGH must be above LOW");
    if (s.mode == Mode::Random && !n["steps"]) {
      ranges_.back() = std::make_pair(lo, hi);  // drawn uniformly per sample
      a.values = {shortest(lo), shortest(hi)};  // the ends, checked like values
      a.value_where = {where(r[0]), where(r[1])};
      return a;
    }
    if (!n["steps"]) fail(n, "range: needs 'steps' (how many values from LOW to HIGH) in mode " + std::string(s.mode == Mode::Zip ? "zip" : "grid"));
    const int steps = whole(n["steps"], "steps", 1, 100000);
    for (int k = 0; k < steps; ++k) {
      a.values.push_back(shortest(steps == 1 ? lo : lo + (hi - lo) * k / (steps - 1)));
      a.value_where.push_back(where(n["steps"]));
    }
    return a;
  }

  void metrics(const YAML::Node& root, Sweep& s) const {
    if (!root["metrics"]) {
      for (const char* m : {"grasp_success", "place_error", "cycle_time", "max_tracking_error", "peak_torque_ratio", "energy"})
        s.metrics.push_back(m);
      return;
    }
    const YAML::Node& m = root["metrics"];
    if (!m.IsSequence() || m.size() == 0) fail(m, "metrics: a non-empty list of metric names");
    for (const YAML::Node& x : m) {
      const std::string name = str(x, "metric");
      try {
        detail::check_metric(name);
      } catch (const Error& e) {
        fail(x, e.what());
      }
      for (const std::string& earlier : s.metrics)
        if (earlier == name) fail(x, "metric '" + name + "' is listed twice");
      s.metrics.push_back(name);
    }
  }

  void rank(const YAML::Node& n, Sweep& s) const {
    keys(n, "rank", {"by", "order", "where"});
    s.rank.at = where(n);
    if (!n["by"]) fail(n, "rank: needs 'by' (a metric)");
    s.rank.by = str(n["by"], "rank by");
    bool known = false;
    for (const std::string& m : s.metrics) known = known || m == s.rank.by;
    if (!known) fail(n["by"], "rank by '" + s.rank.by + "': not one of the sweep's metrics");
    if (n["order"]) {
      const std::string o = str(n["order"], "rank order");
      if (o != "ascending" && o != "descending") fail(n["order"], "rank order is ascending (smallest first) or descending");
      s.rank.descending = o == "descending";
    }
    if (n["where"]) {
      s.rank.where = str(n["where"], "rank where");
      try {
        detail::check_condition(s.rank.where, s.metrics);
      } catch (const Error& e) {
        fail(n["where"], std::string("rank where: ") + e.what());
      }
    }
  }

  void expand(Sweep& s) const {
    const size_t n = s.axes.size();
    std::vector<std::vector<std::string>> rows;
    if (s.mode == Mode::Zip) {
      for (size_t a = 1; a < n; ++a)
        if (s.axes[a].values.size() != s.axes[0].values.size())
          throw Error(s.axes[a].where + ": mode zip pairs the values of every entry, but '" + s.axes[a].label + "' has " +
                      std::to_string(s.axes[a].values.size()) + " values and '" + s.axes[0].label + "' has " +
                      std::to_string(s.axes[0].values.size()) + " values");
      for (size_t k = 0; k < s.axes[0].values.size(); ++k) {
        rows.emplace_back();
        for (size_t a = 0; a < n; ++a) rows.back().push_back(s.axes[a].values[k]);
      }
    } else if (s.mode == Mode::Random) {
      for (int k = 0; k < s.samples; ++k) {
        rows.emplace_back();
        for (size_t a = 0; a < n; ++a) {
          const double u = uniform(s.seed, k, static_cast<int>(a));
          if (ranges_[a]) rows.back().push_back(shortest(ranges_[a]->first + u * (ranges_[a]->second - ranges_[a]->first)));
          else rows.back().push_back(s.axes[a].values[std::min(s.axes[a].values.size() - 1, static_cast<size_t>(u * s.axes[a].values.size()))]);
        }
      }
    } else {
      double count = 1;
      for (const Axis& a : s.axes) count *= static_cast<double>(a.values.size());
      if (count > 100000) throw Error(where(vary_node_) + ": the grid has " + shortest(count) + " variants (at most 100000)");
      std::vector<size_t> k(n, 0);
      while (true) {
        rows.emplace_back();
        for (size_t a = 0; a < n; ++a) rows.back().push_back(s.axes[a].values[k[a]]);
        // The last entry varies fastest.
        size_t a = n;
        while (a > 0 && ++k[a - 1] == s.axes[a - 1].values.size()) k[--a] = 0;
        if (a == 0) break;
      }
    }
    if (rows.empty()) throw Error(where(vary_node_) + ": the sweep has no variants");
    const int width = std::max<int>(3, static_cast<int>(std::to_string(rows.size() - 1).size()));
    for (size_t i = 0; i < rows.size(); ++i) s.variants.push_back({static_cast<int>(i), pad(static_cast<int>(i), width), rows[i]});
  }

  // Every value on its own, built into the scene and read back as the runs will read it: a path
  // that matches nothing or a value its key refuses stops the sweep here, naming the value. The
  // combinations are not checked up front: that read the whole grid serially before any worker
  // started (about 45 ms a variant, 6 % of a short run, 10 points of efficiency at -j 2); a
  // combination that fails fails its own variant when it runs, with the same message, and `klimt
  // check SWEEP` still reads every one.
  void check(const Sweep& s) const {
    detail::Builder builder(s, load_);
    const std::string dir = (fs::path("out") / s.name / "variants").string();
    for (size_t a = 0; a < s.axes.size(); ++a) {
      const Axis& ax = s.axes[a];
      for (size_t k = 0; k < ax.values.size(); ++k) {
        std::vector<std::optional<std::string>> only(s.axes.size());
        only[a] = ax.values[k];
        try {
          builder.check(builder.build(only, "check", dir), dir);
        } catch (const Error& e) {
          throw Error(ax.value_where[k] + ": " + ax.label + " = " + ax.values[k] + ": " + e.what());
        }
      }
    }
  }
};

}  // namespace

Sweep read_sweep_text(const std::string& text, const std::string& source, const LoadOptions& load) {
  return SweepReader(source, load).read(text);
}

Sweep read_sweep(const std::string& path, const LoadOptions& load) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read (no such sweep file?)");
  std::stringstream s;
  s << in.rdbuf();
  return read_sweep_text(s.str(), path, load);
}

Sweep compare_sweep(const std::string& scene, const std::string& robot, const std::vector<std::string>& robot_models,
                    const std::string& gripper, const std::vector<std::string>& gripper_models, const LoadOptions& load) {
  if (robot_models.empty() && gripper_models.empty()) throw Error("compare: give --robots, --grippers or both");
  const Scene base = read_scene(scene);
  // The robot on the ground, and the robot mounted on it.
  std::string root, mounted;
  for (const SceneRobot& r : base.robots)
    if (r.mount_on.empty()) root = r.name;
  for (const SceneRobot& r : base.robots)
    if (r.mount_on == root && mounted.empty()) mounted = r.name;
  const std::string arm = robot.empty() ? root : robot, hand = gripper.empty() ? mounted : gripper;
  if (!gripper_models.empty() && hand.empty())
    throw Error(scene + ": compare --grippers: no robot is mounted on '" + root + "' (name one with --gripper NAME)");
  // The sweep as YAML text, so that it is read and checked like any sweep file; the paths are
  // absolute because the text has no folder of its own.
  auto list = [](const std::vector<std::string>& files) {
    std::string s;
    for (const std::string& f : files) {
      std::error_code ec;
      if (!fs::exists(f, ec)) throw Error("compare: model file '" + f + "' does not exist");
      YAML::Emitter e;
      e << YAML::DoubleQuoted << fs::absolute(f).lexically_normal().string();
      s += (s.empty() ? "" : ", ") + std::string(e.c_str());
    }
    return "[" + s + "]";
  };
  YAML::Emitter sc;
  sc << YAML::DoubleQuoted << fs::absolute(scene).lexically_normal().string();
  std::string text = "# klimt compare\nname: compare-" + base.name + "\nscene: " + sc.c_str() + "\nvary:\n";
  if (!robot_models.empty()) text += "  - {robot: " + arm + ", model: " + list(robot_models) + "}\n";
  if (!gripper_models.empty()) text += "  - {robot: " + hand + ", model: " + list(gripper_models) + "}\n";
  text += "rank: {by: cycle_time, where: \"grasp_success\"}\n";
  const bool grasps = [&] {
    for (const SceneStep& st : base.program)
      if (st.kind == SceneStep::Kind::Attach || (st.kind == SceneStep::Kind::Motion && st.spec.motion.kind == Motion::Kind::Grip))
        return true;
    return false;
  }();
  if (!grasps) text.replace(text.find("rank:"), std::string::npos, "rank: {by: cycle_time}\n");
  return read_sweep_text(text, "klimt-compare.yaml", load);
}

}  // namespace klimt::sweep
