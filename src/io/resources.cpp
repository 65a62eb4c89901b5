// Resolving mesh references (package://, file://, relative and absolute paths) to files.
//
// `package://PKG/rest` is searched, in order, in each folder F of LoadOptions::package_path,
// then of KLIMT_PACKAGE_PATH (colon separated), then in each folder above the robot file
// (nearest first). In every folder F we try F/PKG/rest and, when F itself is named PKG, F/rest.
// `file://path` is the path. A plain relative path is relative to the robot file's folder.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/mesh_file.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"

namespace klimt {
namespace {

namespace fs = std::filesystem;

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

fs::path absolute_normal(const fs::path& p) {
  std::error_code ec;
  fs::path a = fs::absolute(p, ec);
  if (ec) a = p;
  return a.lexically_normal();
}

/// True for an existing regular file (symbolic links followed) that can be opened for reading.
bool readable_file(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec) || ec) return false;
  std::ifstream in(p, std::ios::binary);
  return static_cast<bool>(in);
}

/// The folder of the robot file, absolute; the current folder when there is no file.
fs::path robot_folder(const std::string& source_file) {
  if (source_file.empty()) return absolute_normal(fs::current_path());
  return absolute_normal(fs::path(source_file)).parent_path();
}

std::vector<std::string> split_colon_list(const char* value) {
  std::vector<std::string> parts;
  if (value == nullptr) return parts;
  std::string s(value);
  std::string::size_type start = 0;
  while (start <= s.size()) {
    std::string::size_type end = s.find(':', start);
    if (end == std::string::npos) end = s.size();
    if (end > start) parts.push_back(s.substr(start, end - start));
    start = end + 1;
  }
  return parts;
}

/// Candidates for package://pkg/rest, in search order.
std::vector<fs::path> package_candidates(const std::string& pkg, const std::string& rest,
                                         const fs::path& base_folder, const LoadOptions& options) {
  std::vector<fs::path> folders;
  for (const std::string& f : options.package_path) {
    if (!f.empty()) folders.push_back(absolute_normal(f));
  }
  for (const std::string& f : split_colon_list(std::getenv("KLIMT_PACKAGE_PATH"))) {
    folders.push_back(absolute_normal(f));
  }
  for (fs::path d = base_folder;; d = d.parent_path()) {
    folders.push_back(d);
    if (d == d.root_path() || d.parent_path() == d || d.empty()) break;
  }

  std::vector<fs::path> candidates;
  auto add = [&candidates](const fs::path& p) {
    for (const fs::path& c : candidates) {
      if (c == p) return;  // e.g. <D>/PKG/rest tried already as the package folder itself
    }
    candidates.push_back(p);
  };
  for (const fs::path& d : folders) {
    add((d / pkg / rest).lexically_normal());
    // A folder named like the package is taken to be the package itself.
    fs::path name = d.filename();
    if (name.empty()) name = d.parent_path().filename();  // "dir/" spelled with a slash
    if (name == pkg) add((d / rest).lexically_normal());
  }
  return candidates;
}

}  // namespace

std::string resolve_resource(const std::string& uri_in, const std::string& source_file,
                             const LoadOptions& options, const std::string& context) {
  // FILE.wrl#NODE: one node of a CAD scene graph (io/mesh_file.hpp); the file is what is searched.
  const auto [uri, node] = io::split_mesh_reference(uri_in);
  if (!node.empty()) return resolve_resource(uri, source_file, options, context) + "#" + node;
  const fs::path base_folder = robot_folder(source_file);
  std::vector<fs::path> candidates;
  std::string problem;  // set when the reference itself is malformed

  if (uri.empty()) {
    problem = "empty mesh reference";
  } else if (starts_with(uri, "package://")) {
    std::string body = uri.substr(std::string("package://").size());
    while (!body.empty() && body.front() == '/') body.erase(body.begin());  // package:///pkg
    const std::string::size_type slash = body.find('/');
    const std::string pkg = body.substr(0, slash);
    std::string rest = slash == std::string::npos ? std::string() : body.substr(slash + 1);
    while (!rest.empty() && rest.front() == '/') rest.erase(rest.begin());
    if (pkg.empty() || rest.empty()) {
      problem = "a package URI needs the form package://PACKAGE/PATH";
    } else {
      candidates = package_candidates(pkg, rest, base_folder, options);
    }
  } else if (starts_with(uri, "file://")) {
    const fs::path p(uri.substr(std::string("file://").size()));
    if (p.empty()) {
      problem = "empty file URI";
    } else {
      candidates.push_back(p.is_absolute() ? p.lexically_normal()
                                           : (base_folder / p).lexically_normal());
    }
  } else {
    const fs::path p(uri);
    candidates.push_back(p.is_absolute() ? p.lexically_normal()
                                         : (base_folder / p).lexically_normal());
  }

  for (const fs::path& c : candidates) {
    if (readable_file(c)) return c.string();
  }

  std::string message;
  if (!source_file.empty()) message += source_file + ": ";
  if (!context.empty()) message += context + ": ";
  message += "mesh '" + uri + "' not found";
  if (!problem.empty()) {
    message += " (" + problem + ")";
  } else {
    message += "; searched: ";
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      if (i > 0) message += ", ";
      message += candidates[i].string();
    }
  }
  throw Error(message);
}

}  // namespace klimt
