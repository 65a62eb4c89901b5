// A variant's files: the base scene with the variant's values set, its robots' model files
// swapped or edited (an edited robot file is written beside the scene), and every path the
// files hold made relative to the folder they are written to.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/yaml_util.hpp"
#include "klimt/library.hpp"
#include "klimt/error.hpp"
#include "klimt/model.hpp"
#include "klimt/scene.hpp"
#include "sweep/internal.hpp"

namespace klimt::sweep::detail {

namespace fs = std::filesystem;

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool is_uri_or_absolute(const std::string& p) {
  return p.rfind("package://", 0) == 0 || p.rfind("file://", 0) == 0 || (!p.empty() && p[0] == '/');
}

// A model reference as a file: a catalogue entry ("library:NAME") is its file in the catalogue, so
// that robot-file keys can edit it as any other; a relative path is relative to `dir`.
std::string model_file(const std::string& m, const std::string& dir) {
  if (library::is_reference(m)) return library::path_of(m);
  return fs::path(m).is_relative() ? (fs::path(dir) / m).lexically_normal().string() : m;
}

// `path` (relative to `from_dir`, or absolute) as seen from `to_dir`.
std::string rebase(const std::string& path, const std::string& from_dir, const std::string& to_dir) {
  fs::path p(path);
  if (p.is_relative()) p = fs::path(from_dir) / p;
  const fs::path abs = fs::absolute(p).lexically_normal(), dir = fs::absolute(to_dir).lexically_normal();
  // Relative when the two share a folder below the root (a checkout and its out/), else absolute.
  const bool shared = std::distance(abs.begin(), abs.end()) > 1 && std::distance(dir.begin(), dir.end()) > 1 &&
                      *std::next(abs.begin()) == *std::next(dir.begin());
  const fs::path rel = abs.lexically_relative(dir);
  return rel.empty() || !shared ? abs.string() : rel.string();
}

// Relative mesh references of a robot file (`mesh: FILE` or `mesh: {file: FILE}`), anywhere in it.
void rebase_meshes(YAML::Node n, const std::string& from_dir, const std::string& to_dir) {
  if (n.IsSequence()) {
    for (YAML::Node e : n) rebase_meshes(e, from_dir, to_dir);
    return;
  }
  if (!n.IsMap()) return;
  for (auto kv : n) {
    YAML::Node v = kv.second;
    if (kv.first.IsScalar() && kv.first.Scalar() == "mesh") {
      if (v.IsScalar() && !is_uri_or_absolute(v.Scalar())) {
        n["mesh"] = rebase(v.Scalar(), from_dir, to_dir);
      } else if (v.IsMap() && v["file"] && v["file"].IsScalar() && !is_uri_or_absolute(v["file"].Scalar())) {
        v["file"] = rebase(v["file"].Scalar(), from_dir, to_dir);
      }
      continue;
    }
    rebase_meshes(v, from_dir, to_dir);
  }
}

std::string emit(const YAML::Node& n, const std::string& header) {
  YAML::Emitter e;
  e << n;
  return header + e.c_str() + "\n";
}

bool yaml_file(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  return ext == ".yaml" || ext == ".yml";
}

}  // namespace

std::string strip_location(const std::string& message, const std::string& source) {
  if (message.rfind(source, 0) != 0) return message;
  size_t i = source.size();
  if (i < message.size() && message[i] == ':') {
    size_t j = i + 1;
    while (j < message.size() && std::isdigit(static_cast<unsigned char>(message[j]))) ++j;
    if (j > i + 1) i = j;
  }
  if (message.compare(i, 2, ": ") == 0) i += 2;
  return message.substr(i);
}

std::string digest(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

Builder::Builder(const Sweep& sweep, const LoadOptions& load) : sweep_(sweep), load_(load) {
  scene_dir_ = fs::path(sweep.scene).parent_path().string();
  sweep_dir_ = fs::path(sweep.source).parent_path().string();
  scene_text_ = read_text(sweep.scene);
  scene_ = klimt::detail::load_yaml(scene_text_, sweep.scene);
  base_name_ = scene_["name"] && scene_["name"].IsScalar() ? scene_["name"].Scalar() : fs::path(sweep.scene).stem().string();
  for (const Axis& a : sweep.axes) paths_.push_back(a.path.empty() ? std::vector<Segment>{} : parse_path(a.path));
}

std::string Builder::base_model(const std::string& robot) const {
  for (const YAML::Node& r : scene_["robots"])
    if (r["name"] && r["name"].Scalar() == robot && r["model"]) {
      const std::string m = expand_path_variables(r["model"].Scalar(), scene_dir_, sweep_.scene + ": robot '" + robot + "'");
      return model_file(m, scene_dir_);
    }
  throw Error("no robot named '" + robot + "' in scene " + sweep_.scene);
}

const YAML::Node& Builder::robot_yaml(const std::string& path) const {
  auto it = robots_.find(path);
  if (it == robots_.end()) it = robots_.emplace(path, klimt::detail::load_yaml(read_text(path), path)).first;
  return it->second;
}

VariantFiles Builder::build(const std::vector<std::optional<std::string>>& values, const std::string& id,
                            const std::string& variants_dir) const {
  VariantFiles f;
  f.scene_file = id + ".yaml";
  YAML::Node scene = YAML::Clone(scene_);
  scene["name"] = base_name_ + "-" + id;
  std::string header = "# Variant " + id + " of the sweep " + sweep_.source + " over " + sweep_.scene + ":\n";
  // Scene keys first; then model swaps; then edits of the robot files in effect.
  for (size_t a = 0; a < sweep_.axes.size(); ++a)
    if (values[a] && sweep_.axes[a].robot.empty()) {
      header += "#   " + sweep_.axes[a].label + " = " + *values[a] + "\n";
      set_path(scene, paths_[a], sweep_.axes[a].path, klimt::detail::load_yaml(*values[a], sweep_.source));
    }
  std::map<std::string, std::string> model;  // robot -> model file in effect (resolved)
  for (YAML::Node r : scene["robots"]) {
    if (!r.IsMap() || !r["name"] || !r["model"]) continue;
    const std::string name = r["name"].Scalar();
    const std::string m = expand_path_variables(r["model"].Scalar(), scene_dir_, sweep_.scene + ": robot '" + name + "'");
    model[name] = model_file(m, scene_dir_);
  }
  for (size_t a = 0; a < sweep_.axes.size(); ++a)
    if (values[a] && !sweep_.axes[a].robot.empty() && sweep_.axes[a].path.empty()) {
      header += "#   " + sweep_.axes[a].label + " = " + *values[a] + "\n";
      model[sweep_.axes[a].robot] = model_file(*values[a], sweep_dir_);
    }
  std::map<std::string, YAML::Node> edited;
  for (size_t a = 0; a < sweep_.axes.size(); ++a) {
    const Axis& ax = sweep_.axes[a];
    if (!values[a] || ax.robot.empty() || ax.path.empty()) continue;
    header += "#   " + ax.label + " = " + *values[a] + "\n";
    const std::string& file = model.at(ax.robot);
    if (!yaml_file(file))
      throw Error("robot '" + ax.robot + "': " + file + " is not a klimt YAML robot file; paths edit YAML files (convert it with klimt convert)");
    auto it = edited.find(ax.robot);
    if (it == edited.end()) it = edited.emplace(ax.robot, YAML::Clone(robot_yaml(file))).first;
    try {
      set_path(it->second, paths_[a], ax.path, klimt::detail::load_yaml(*values[a], sweep_.source));
    } catch (const Error& e) {
      throw Error("robot '" + ax.robot + "' (" + file + "): " + e.what());
    }
  }
  for (auto& [robot, node] : edited) {
    const std::string file = id + "." + robot + ".yaml";
    rebase_meshes(node, fs::path(model.at(robot)).parent_path().string(), variants_dir);
    f.models.emplace_back(file, emit(node, "# " + model.at(robot) + " as variant " + id + " of " + sweep_.source + " edits it\n"));
  }
  // Every path in the scene, relative to the variants' folder.
  for (YAML::Node r : scene["robots"]) {
    if (!r.IsMap() || !r["name"] || !r["model"]) continue;
    const std::string name = r["name"].Scalar();
    r["model"] = edited.count(name) ? id + "." + name + ".yaml" : rebase(model.at(name), ".", variants_dir);
  }
  if (scene["objects"] && scene["objects"].IsSequence())
    for (YAML::Node o : scene["objects"])
      if (o.IsMap() && o["mesh"] && o["mesh"].IsScalar()) {
        const std::string m = expand_path_variables(o["mesh"].Scalar(), scene_dir_, sweep_.scene + ": object mesh");
        if (!is_uri_or_absolute(m)) o["mesh"] = rebase(m, scene_dir_, variants_dir);
      }
  f.scene_text = emit(scene, header);
  std::string all = f.scene_text;
  for (const auto& [file, text] : f.models) all += "\n" + file + "\n" + text;
  f.digest = digest(all);
  return f;
}

void Builder::check(const VariantFiles& f, const std::string& variants_dir) const {
  const std::string scene_path = (fs::path(variants_dir) / f.scene_file).string();
  try {
    read_scene_text(f.scene_text, scene_path);
  } catch (const Error& e) {
    throw Error(strip_location(e.what(), scene_path));
  }
  for (const auto& [file, text] : f.models) {
    const std::string path = (fs::path(variants_dir) / file).string();
    try {
      compile(read_yaml_robot(text, path, load_));
    } catch (const Error& e) {
      throw Error("robot file: " + strip_location(e.what(), path));
    }
  }
}

}  // namespace klimt::sweep::detail
