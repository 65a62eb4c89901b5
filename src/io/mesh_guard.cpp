// What a mesh file must be before it reaches the importer (assimp): a regular file of bounded
// size, and for Collada, index lists that hold only indices. assimp 5.2's Collada parser loops
// without end, growing its index array until memory runs out, on a <p> list with any other
// character in it (found by tests/fuzz/fuzz_mesh: one stray quote in a real Panda mesh); the file
// is refused here instead, with its line.
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "klimt/error.hpp"
#include "klimt/check.hpp"

namespace fs = std::filesystem;

namespace klimt {
namespace {

std::string lower_extension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

int line_at(const std::string& text, std::size_t pos) {
  int line = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) line += text[i] == '\n';
  return line;
}

// The index lists of Collada primitives: <p>, <vcount> and polygon holes <h>. Attributes are
// allowed on the opening tag (none are defined, but a tag must be recognised whatever follows).
void check_collada_indices(const std::string& path, const std::string& text) {
  for (const char* tag : {"p", "vcount", "h"}) {
    const std::string open = std::string("<") + tag;
    const std::string close = std::string("</") + tag + ">";
    std::size_t pos = 0;
    while ((pos = text.find(open, pos)) != std::string::npos) {
      const std::size_t after = pos + open.size();
      if (after >= text.size() || (text[after] != '>' && !std::isspace(static_cast<unsigned char>(text[after])))) {
        pos = after;  // another element (<param>, <phong>, ...)
        continue;
      }
      const std::size_t body = text.find('>', after);
      if (body == std::string::npos) return;  // malformed XML: the importer refuses it itself
      if (text[body - 1] == '/') {            // <p/>
        pos = body;
        continue;
      }
      const std::size_t end = text.find(close, body);
      const std::size_t stop = end == std::string::npos ? text.size() : end;
      for (std::size_t i = body + 1; i < stop; ++i) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        if (std::isdigit(c) || std::isspace(c)) continue;
        throw Error(path + ":" + std::to_string(line_at(text, i)) + ": Collada <" + tag + "> index list holds '" +
                    (std::isprint(c) ? std::string(1, static_cast<char>(c)) : "\\x" + [&] {
                      char b[3];
                      std::snprintf(b, sizeof b, "%02x", c);
                      return std::string(b);
                    }()) +
                    "', where only non-negative integers may stand");
      }
      pos = stop;
    }
  }
}

}  // namespace

void check_mesh_file(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw Error(path + ": mesh file not found");
  if (!fs::is_regular_file(st)) throw Error(path + ": not a regular file (a mesh must be a file, not a device, folder or pipe)");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw Error(path + ": cannot read the mesh file (" + ec.message() + ")");
  if (size > kMaxMeshFileBytes)
    throw Error(path + ": mesh file of " + std::to_string(size >> 20) + " MiB is over the limit of " +
                std::to_string(kMaxMeshFileBytes >> 20) + " MiB (simplify it: a robot link needs far fewer triangles)");
  if (lower_extension(path) == ".dae") {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path + ": cannot read the mesh file (" + std::strerror(errno) + ")");
    std::stringstream s;
    s << in.rdbuf();
    check_collada_indices(path, s.str());
  }
}

}  // namespace klimt
