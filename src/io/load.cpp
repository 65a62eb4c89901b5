// Loading and saving robot files by extension.
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "io/mesh_paths.hpp"
#include "io/mesh_file.hpp"
#include "klimt/cad.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/library.hpp"

namespace klimt {
namespace fs = std::filesystem;

namespace {

std::string extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool is_urdf(const std::string& ext) { return ext == ".urdf" || ext == ".xml"; }
bool is_yaml(const std::string& ext) { return ext == ".yaml" || ext == ".yml"; }

}  // namespace

Chain load_robot(const std::string& path, const LoadOptions& options) {
  // "library:NAME" is a catalogue entry wherever a robot file is accepted.
  if (library::is_reference(path)) return load_robot(library::path_of(path), options);
  const std::string ext = extension(path);
  // CAD robot files (issue 12): OpenHRP/Choreonoid VRML97 robots.
  if (io::is_scene_graph_file(path)) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw Error(path + ": no such file");
    return cad::read_openhrp(path, options);
  }
  if (!is_urdf(ext) && !is_yaml(ext))
    throw Error(path + ": unknown robot file type '" + ext + "' (expected .urdf, .xml, .yaml, .yml, or an OpenHRP .wrl)");
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error(path + ": no such file");
  // A robot file is kilobytes; a huge one is refused before it is read (and parsed for minutes).
  constexpr std::uintmax_t kMaxRobotFileBytes = std::uintmax_t{16} << 20;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > kMaxRobotFileBytes)
    throw Error(path + ": robot file of " + std::to_string(size >> 20) + " MiB is over the limit of " +
                std::to_string(kMaxRobotFileBytes >> 20) + " MiB");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;  // the open's reason ("Permission denied"), where it left one
    throw Error(path + ": cannot be read" + (err != 0 ? " (" + std::generic_category().message(err) + ")" : ""));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  if (text.find('\0') != std::string::npos) throw Error(path + ": not a text file (binary data)");
  if (ext == ".xml") {
    // OpenRAVE and GraspIt robots are XML too: told apart by their elements.
    const std::string format = cad::xml_robot_format(text);
    if (format == "openrave") return cad::read_openrave(path, options);
    if (format == "graspit") return cad::read_graspit(path, options);
  }
  return is_urdf(ext) ? read_urdf(text, path, options) : read_yaml_robot(text, path, options);
}

void save_robot(const Chain& chain, const std::string& path) {
  const std::string ext = extension(path);
  fs::path out(path);
  const std::string dir = out.has_parent_path() ? fs::absolute(out.parent_path()).string() : fs::current_path().string();
  std::string text;
  if (is_urdf(ext)) text = write_urdf(chain, dir);
  else if (is_yaml(ext)) text = write_yaml_robot(chain, dir);
  else throw Error(path + ": unknown robot file type '" + ext + "' (expected .urdf or .yaml)");
  write_file_atomically(path, text);
}

void write_file_atomically(const std::string& path, const std::string& text) {
  // Write next to the target, then rename: a failure never leaves a half-written file.
  const fs::path out(path);
  const fs::path tmp = out.string() + ".tmp";
  {
    errno = 0;
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw Error(path + ": cannot be written (" + std::strerror(errno ? errno : EIO) + ")");
    // Test hook (tests/integration/reliability_test.cpp): KLIMT_TEST_FULL_DISK=NAME makes the write
    // of a file called NAME fail as a full disk would, half-way through, where no tmpfs can be
    // mounted to fill a real one.
    const char* full = std::getenv("KLIMT_TEST_FULL_DISK");
    if (full && out.filename() == full) {
      f.write(text.data(), static_cast<std::streamsize>(text.size() / 2));
      f.close();
      fs::remove(tmp);
      throw Error(path + ": writing failed (" + std::strerror(ENOSPC) + ")");
    }
    errno = 0;
    f << text;
    f.close();
    if (!f) {
      const int err = errno ? errno : EIO;
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error(path + ": writing failed (" + std::strerror(err) + ")");
    }
  }
  std::error_code ec;
  fs::rename(tmp, out, ec);
  if (ec) {
    fs::remove(tmp);
    throw Error(path + ": cannot be written (" + ec.message() + ")");
  }
}

std::string detail::mesh_reference(const Geometry& g, const std::string& out_dir) {
  if (g.mesh_uri.rfind("package://", 0) == 0 || g.mesh_uri.rfind("file://", 0) == 0 ||
      fs::path(g.mesh_uri).is_absolute())
    return g.mesh_uri;
  if (out_dir.empty() || g.mesh_path.empty()) return g.mesh_uri;
  return fs::path(g.mesh_path).lexically_relative(fs::absolute(out_dir).lexically_normal()).string();
}

}  // namespace klimt
