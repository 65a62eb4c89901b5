// What a mesh file must be before it reaches the importer (assimp): a regular file of bounded
// size, and for Collada, index lists that hold only indices and primitives whose declared sizes
// the file can hold. assimp 5.2's Collada parser (ColladaParser::ReadPrimitives):
// - loops without end, growing its index array until memory runs out, on a <p> list with any
//   character its tokenizer does not skip: one stray quote in a real Panda mesh, or a form feed
//   (both found by tests/fuzz/fuzz_mesh). It skips only space, tab, CR and LF, not every
//   isspace() character;
// - reserves count x vertices-per-primitive x (largest input offset + 1) indices before reading
//   any: a 13 kB file with count="100000000" asks for gigabytes.
// Such files are refused here instead, with their line.
#include <algorithm>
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

// The characters assimp's index tokenizer steps over (SkipSpacesAndLineEnd).
bool index_separator(unsigned char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

std::string printable(unsigned char c) {
  if (std::isprint(c)) return std::string(1, static_cast<char>(c));
  char b[5];
  std::snprintf(b, sizeof b, "\\x%02x", c);
  return b;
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
        if (std::isdigit(c) || index_separator(c)) continue;
        throw Error(path + ":" + std::to_string(line_at(text, i)) + ": Collada <" + tag + "> index list holds '" +
                    printable(c) + "', where only non-negative integers separated by spaces, tabs or line ends may stand");
      }
      pos = stop;
    }
  }
}

// The value of attribute `name` among the attributes text[begin, end) of an opening tag (any
// white space between them), or -1 when absent; a value that is not a plain non-negative
// integer (or is larger than any file) counts as huge.
double attribute_number(const std::string& document, std::size_t begin, std::size_t stop, const char* name) {
  std::string text = " " + document.substr(begin, stop - begin);
  for (char& c : text) c = std::isspace(static_cast<unsigned char>(c)) ? ' ' : c;
  const std::size_t end = text.size();
  const std::string key = std::string(" ") + name + "=";
  const std::size_t pos = text.find(key);
  if (pos == std::string::npos) return -1;
  std::size_t i = pos + key.size();
  if (i < end && (text[i] == '"' || text[i] == '\'')) ++i;
  double v = 0;
  std::size_t digits = 0;
  while (i < end && std::isdigit(static_cast<unsigned char>(text[i])) && digits < 20) v = v * 10 + (text[i++] - '0'), ++digits;
  return v;  // 0 without digits: anything else assimp reads as 0 or refuses itself
}

// Primitive elements and the indices a vertex of each takes (<polylist> and <polygons> state
// theirs in <vcount> or in their lists; assimp reserves nothing up front for those).
struct PrimitiveKind {
  const char* tag;
  double vertices;
};
constexpr PrimitiveKind kPrimitives[] = {{"triangles", 3}, {"lines", 2}, {"polylist", 1}, {"polygons", 1},
                                         {"tristrips", 1}, {"trifans", 1}, {"linestrips", 1}};

// A primitive declares `count` primitives of `vertices` corners with inputs at offsets up to
// `max_offset`: its index list then holds count x vertices x (max_offset + 1) numbers of at least
// two bytes each (a digit and a separator). More than the file can hold is refused before assimp
// reserves room for it.
void check_collada_sizes(const std::string& path, const std::string& text) {
  const double limit = static_cast<double>(text.size());
  for (const PrimitiveKind& kind : kPrimitives) {
    const std::string open = std::string("<") + kind.tag;
    const std::string close = std::string("</") + kind.tag + ">";
    std::size_t pos = 0;
    while ((pos = text.find(open, pos)) != std::string::npos) {
      const std::size_t after = pos + open.size();
      if (after >= text.size() || (text[after] != '>' && !std::isspace(static_cast<unsigned char>(text[after])))) {
        pos = after;
        continue;
      }
      const std::size_t tag_end = text.find('>', after);
      if (tag_end == std::string::npos) return;  // malformed XML: the importer refuses it
      const double count = std::max(0.0, attribute_number(text, after, tag_end, "count"));
      const std::size_t body_end = std::min(text.find(close, tag_end), text.size());
      double max_offset = 0;
      for (std::size_t in = text.find("<input", tag_end); in != std::string::npos && in < body_end;
           in = text.find("<input", in + 6)) {
        const std::size_t in_end = std::min(text.find('>', in), body_end);
        max_offset = std::max(max_offset, attribute_number(text, in + 6, in_end, "offset"));
      }
      double corners = count * kind.vertices;
      if (std::string(kind.tag) == "polylist") {  // assimp reserves the sum of <vcount>
        const std::size_t vc = text.find("<vcount>", tag_end);
        if (vc != std::string::npos && vc < body_end) {
          corners = 0;
          const std::size_t vc_end = std::min(text.find('<', vc + 8), body_end);
          double v = 0;
          for (std::size_t i = vc + 8; i <= vc_end; ++i) {
            if (i < vc_end && std::isdigit(static_cast<unsigned char>(text[i]))) {
              v = v * 10 + (text[i] - '0');
            } else {
              corners += v;
              v = 0;
            }
          }
        }
      }
      const double indices = corners * (max_offset + 1);
      if (count > limit || max_offset > limit || 2 * indices > limit + 2)
        throw Error(path + ":" + std::to_string(line_at(text, pos)) + ": Collada <" + kind.tag + "> declares " +
                    std::to_string(static_cast<long long>(std::min(count, 1e18))) + " primitives with inputs up to offset " +
                    std::to_string(static_cast<long long>(std::min(max_offset, 1e18))) + ", more indices than the file's " +
                    std::to_string(text.size()) + " bytes can hold");
      pos = tag_end;
    }
  }
  // Data arrays: assimp reserves `count` values before reading them.
  for (const char* tag : {"float_array", "int_array", "Name_array", "IDREF_array", "bool_array", "SIDREF_array"}) {
    const std::string open = std::string("<") + tag;
    for (std::size_t pos = text.find(open); pos != std::string::npos; pos = text.find(open, pos + open.size())) {
      const std::size_t tag_end = text.find('>', pos);
      if (tag_end == std::string::npos) return;
      const double count = attribute_number(text, pos + open.size(), tag_end, "count");
      if (2 * count > limit + 2)
        throw Error(path + ":" + std::to_string(line_at(text, pos)) + ": Collada <" + tag + "> declares " +
                    std::to_string(static_cast<long long>(std::min(count, 1e18))) + " values, more than the file's " +
                    std::to_string(text.size()) + " bytes can hold");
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
    const std::string text = s.str();
    check_collada_indices(path, text);
    check_collada_sizes(path, text);
  }
}

}  // namespace klimt
