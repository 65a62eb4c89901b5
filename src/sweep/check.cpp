// klimt check SWEEP.yaml (check.hpp): the sweep read as `klimt sweep` reads it, then every variant's
// scene checked as `klimt check SCENE` checks one, from files written to a temporary folder.
#include <stdlib.h>

#include <filesystem>
#include <cctype>
#include <fstream>
#include <sstream>

#include "klimt/check.hpp"
#include "klimt/error.hpp"
#include "io/yaml_util.hpp"
#include "sweep/internal.hpp"

namespace fs = std::filesystem;

namespace klimt::sweep {
namespace {

// The variants' files live here while they are checked; removed on every way out.
struct TempFolder {
  std::string path;
  TempFolder() {
    std::string t = (fs::temp_directory_path() / "klimt-check-XXXXXX").string();
    if (!mkdtemp(t.data())) throw Error("check: cannot make a temporary folder in " + fs::temp_directory_path().string());
    path = t;
  }
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f.flush()) throw Error("check: cannot write " + path);
}

}  // namespace

CheckReport check_sweep_file(const std::string& path, const LoadOptions& options) {
  CheckReport r;
  Sweep s;
  {
    WarningHandler previous = set_warning_handler([&r](const std::string& w) { r.warnings.push_back(w); });
    try {
      s = read_sweep(path, options);
    } catch (const Error& e) {
      r.errors.push_back(e.what());
    }
    set_warning_handler(previous);
    if (!r.errors.empty()) return r;
  }
  TempFolder tmp;
  const detail::Builder builder(s, options);
  int ok = 0;
  for (const Variant& v : s.variants) {
    const std::vector<std::optional<std::string>> values(v.values.begin(), v.values.end());
    const detail::VariantFiles f = builder.build(values, v.id, tmp.path);
    for (const auto& [file, text] : f.models) write((fs::path(tmp.path) / file).string(), text);
    const std::string scene = (fs::path(tmp.path) / f.scene_file).string();
    write(scene, f.scene_text);
    const CheckReport vr = check_scene_file(scene, options);
    // Messages name the variant, not the temporary file.
    auto rename = [&](const std::string& m) {
      std::string out = m;
      for (std::size_t p; (p = out.find(scene)) != std::string::npos;) out.replace(p, scene.size(), "variant " + v.id);
      for (std::size_t p; (p = out.find(tmp.path + "/")) != std::string::npos;) out.replace(p, tmp.path.size() + 1, "");
      return path + ": " + out;
    };
    for (const std::string& e : vr.errors) r.errors.push_back(rename(e));
    for (const std::string& w : vr.warnings) r.warnings.push_back(rename(w));
    ok += vr.errors.empty();
  }
  r.summary = "'" + s.name + "': " + std::to_string(s.variants.size()) + " variants of " + s.scene + ", " +
              std::to_string(ok) + " check";
  return r;
}

CheckReport check_file(const std::string& path, const LoadOptions& options) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".yaml" || ext == ".yml") {
    YAML::Node root;
    try {
      std::ifstream in(path, std::ios::binary);
      std::stringstream text;
      text << in.rdbuf();
      root = klimt::detail::load_yaml(text.str(), path);
    } catch (const Error&) {
      // not YAML: the robot reader says why, with the line
    }
    if (root.IsMap() && root["vary"]) return check_sweep_file(path, options);
    if (root.IsMap() && root["robots"]) return check_scene_file(path, options);
  }
  return check_robot_file(path, options);
}

}  // namespace klimt::sweep
