#include "cli/common.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <cmath>

#include "io/number.hpp"
#include "klimt/error.hpp"

namespace klimt::cli {

void add_package_path(CLI::App* sub, Globals& globals) {
  sub->add_option("--package-path", globals.package_path,
                  "Folder searched for package:// URIs (repeatable; also KLIMT_PACKAGE_PATH)");
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Chain load_chain(const std::string& path, const Globals& globals) {
  LoadOptions options;
  options.package_path = globals.package_path;
  return load_robot(path, options);
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = std::min(text.find(sep, begin), text.size());
    const std::string item = text.substr(begin, end - begin);
    const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    out.push_back(b == std::string::npos ? "" : item.substr(b, e - b + 1));
    if (end == text.size()) return out;
    begin = end + 1;
  }
}

double parse_finite(const std::string& text, const std::string& what) {
  // The files' grammar, so that `--q 0,pi/2` reads as a program's `q: [0, pi/2]` does; but a
  // value given on the command line is always a finite one (no .inf or .nan).
  const std::optional<double> v = detail::parse_number(text);
  if (!v || !std::isfinite(*v)) throw Error(what + ": '" + text + "' is not a finite number");
  return *v;
}

std::vector<double> parse_numbers(const std::string& text, const std::string& what) {
  const std::vector<std::string> items = split(text, ',');
  std::vector<double> out;
  for (std::size_t i = 0; i < items.size(); ++i)
    out.push_back(parse_finite(items[i], items.size() > 1 ? what + " value " + std::to_string(i + 1) : what));
  return out;
}

Eigen::VectorXd parse_q(const Model& model, const std::string& spec) {
  Eigen::VectorXd q = model.q_initial;
  if (spec.empty()) return q;
  const std::vector<std::string> items = split(spec, ',');
  if (spec.find('=') == std::string::npos) {
    if (static_cast<int>(items.size()) != model.nq) {
      std::string names;
      for (int j : model.independent) names += (names.empty() ? "" : ", ") + model.joints[j].name;
      throw Error("--q: " + std::to_string(items.size()) + " values given, the model has " +
                  std::to_string(model.nq) + " independent coordinates (" + names + ")");
    }
    const std::vector<double> values = parse_numbers(spec, "--q");
    for (int i = 0; i < model.nq; ++i) q[i] = values[static_cast<std::size_t>(i)];
    return q;
  }
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw Error("--q: '" + item + "' is not NAME=VALUE (do not mix both forms)");
    const std::string name = item.substr(0, eq);
    // require_joint, not require_coordinate: the command line says what to give instead.
    const JointInfo& ji = model.joints[require_joint(model, name, "--q")];
    if (ji.iq < 0) throw Error("--q: joint '" + name + "' is dependent; give the joints it depends on");
    if (ji.nq != 1) throw Error("--q: joint '" + name + "' is floating; give all values in order instead");
    q[ji.iq] = parse_finite(item.substr(eq + 1), "--q " + name);
  }
  return q;
}

nlohmann::json pose_json(const std::string& name, const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond quat(X.linear());
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(X.matrix()(r, c));
  const Eigen::Vector3d p = X.translation();
  return {{"frame", name},
          {"xyz", {p.x(), p.y(), p.z()}},
          {"quat_wxyz", {quat.w(), quat.x(), quat.y(), quat.z()}},
          {"matrix", m}};
}

}  // namespace klimt::cli
