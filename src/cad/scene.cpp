// The scene-graph reader on Coin3D (scene.hpp).
#include "cad/scene.hpp"

#include <Inventor/SbMatrix.h>
#include <Inventor/SbViewportRegion.h>
#include <Inventor/SoDB.h>
#include <Inventor/SoInput.h>
#include <Inventor/SoPrimitiveVertex.h>
#include <Inventor/VRMLnodes/SoVRMLColor.h>
#include <Inventor/VRMLnodes/SoVRMLCoordinate.h>
#include <Inventor/VRMLnodes/SoVRMLIndexedFaceSet.h>
#include <Inventor/VRMLnodes/SoVRMLInline.h>
#include <Inventor/VRMLnodes/SoVRMLNormal.h>
#include <Inventor/VRMLnodes/SoVRMLTransform.h>
#include <Inventor/actions/SoCallbackAction.h>
#include <Inventor/actions/SoSearchAction.h>
#include <Inventor/errors/SoReadError.h>
#include <Inventor/misc/SoProtoInstance.h>
#include <Inventor/nodes/SoFaceSet.h>
#include <Inventor/nodes/SoGroup.h>
#include <Inventor/nodes/SoIndexedFaceSet.h>
#include <Inventor/nodes/SoSeparator.h>
#include <Inventor/nodes/SoWWWInline.h>
#include <Inventor/nodes/SoMatrixTransform.h>
#include <Inventor/fields/SoMFNode.h>
#include <Inventor/lists/SoPathList.h>
#include <Inventor/SoPath.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>

#include "klimt/check.hpp"
#include "klimt/error.hpp"

namespace klimt::cad {
namespace {

namespace fs = std::filesystem;

// ---- Reading text ------------------------------------------------------------------------

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// gzip-compressed VRML (.wrl.gz, .wrz) is inflated here, whatever the build of Coin supports.
std::string gunzip(const std::string& path, const std::string& data) {
  z_stream z{};
  if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK) throw Error(path + ": cannot inflate (zlib)");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  std::string out;
  char buffer[1 << 16];
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(buffer);
    z.avail_out = sizeof buffer;
    rc = inflate(&z, Z_NO_FLUSH);
    out.append(buffer, sizeof buffer - z.avail_out);
    if (out.size() > kMaxMeshFileBytes) {
      inflateEnd(&z);
      throw Error(path + ": inflates to more than " + std::to_string(kMaxMeshFileBytes >> 20) + " MiB");
    }
  }
  inflateEnd(&z);
  if (rc != Z_STREAM_END) throw Error(path + ": corrupt gzip data (" + (z.msg ? z.msg : "zlib error") + ")");
  return out;
}

std::string file_text(const std::string& path) {
  std::string data = read_bytes(path);
  if (data.size() >= 2 && static_cast<unsigned char>(data[0]) == 0x1f && static_cast<unsigned char>(data[1]) == 0x8b)
    data = gunzip(path, data);
  return data;
}

// ---- Coin set-up and errors -------------------------------------------------------------

struct ReadContext {
  const std::string* path = nullptr;
  const std::string* text = nullptr;  // as given to Coin
  SoInput* input = nullptr;
  int line_offset = 0;  // lines klimt added before the file's own (a header)
  std::vector<std::string> errors;
};
thread_local ReadContext* current_read = nullptr;

// "Coin read error: MESSAGE\n\tOccurred at line N in FILE" -> FILE:LINE:COLUMN: MESSAGE.
void on_read_error(const SoError* error, void*) {
  if (!current_read) return;
  std::string s = error->getDebugString().getString();
  const std::string prefix = "Coin read error: ";
  if (s.rfind(prefix, 0) == 0) s.erase(0, prefix.size());
  int line = 0;
  const std::size_t at = s.find("Occurred at line");
  if (at != std::string::npos) {
    line = std::atoi(s.c_str() + at + std::strlen("Occurred at line"));
    s.erase(at);
  }
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  // The column: where Coin's reading stood, on that line of the text.
  int column = 0;
  if (line > 0 && current_read->input && current_read->text) {
    const std::string& text = *current_read->text;
    const std::size_t offset = std::min(current_read->input->getNumBytesRead(), text.size());
    std::size_t line_start = 0;
    int l = 1;
    for (std::size_t i = 0; i < text.size() && l < line; ++i)
      if (text[i] == '\n') {
        ++l;
        line_start = i + 1;
      }
    if (offset >= line_start) {
      const std::size_t eol = text.find('\n', line_start);
      column = static_cast<int>(std::min(offset, eol == std::string::npos ? text.size() : eol) - line_start) + 1;
    }
  }
  line -= current_read->line_offset;
  std::string where = *current_read->path;
  if (line > 0) where += ":" + std::to_string(line) + (column > 0 ? ":" + std::to_string(column) : "");
  current_read->errors.push_back(where + ": " + s);
}

// Inline nodes (VRML97 Inline, VRML 1.0 WWWInline) are read by klimt (relative paths, own DEF
// scope, cycles): Coin must not fetch them.
void no_fetch(const SbString&, void*, SoVRMLInline*) {}
void no_fetch_www(const SbString&, void*, SoWWWInline*) {}

void init_coin() {
  static bool done = false;
  if (done) return;
  SoDB::init();
  SoReadError::setHandlerCallback(on_read_error, nullptr);
  SoVRMLInline::setReadAsSoFile(FALSE);
  SoVRMLInline::setFetchURLCallBack(no_fetch, nullptr);
  SoWWWInline::setReadAsSoFile(FALSE);
  SoWWWInline::setFetchURLCallBack(no_fetch_www, nullptr);
  done = true;
}

Eigen::Matrix4d to_eigen(const SbMatrix& m) {
  // Coin multiplies row vectors (p' = p M): the transpose of the column convention.
  Eigen::Matrix4d e;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) e(r, c) = m[c][r];
  return e;
}

// ---- Documents -----------------------------------------------------------------------------

struct CacheEntry {
  fs::file_time_type mtime;
  std::shared_ptr<const Document> document;
};
std::map<std::string, CacheEntry>& cache() {
  static std::map<std::string, CacheEntry> c;
  return c;
}

std::string chain_text(const std::vector<std::string>& stack, const std::string& last) {
  std::string s;
  for (const std::string& f : stack) s += f + " -> ";
  return s + last;
}

std::shared_ptr<const Document> read_document_in(const std::string& path, std::vector<std::string>& stack);

// Inventor's File {} nodes are read by Coin itself, which follows a cycle until the stack runs out:
// the files they name are walked first, and a cycle or a missing file is refused.
void check_file_nodes(const std::string& path, const std::string& text, std::vector<std::string>& stack, int depth) {
  if (text.find("File") == std::string::npos) return;
  if (depth > 32) throw Error(path + ": File {} nodes nested more than 32 deep: " + chain_text(stack, path));
  // (A plain scan, not std::regex: GCC 12 under -fsanitize warns inside <regex>, and -Werror.)
  auto ident = [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'; };
  auto skip_space = [&](std::size_t i) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    return i;
  };
  for (std::size_t at = text.find("File"); at != std::string::npos; at = text.find("File", at + 4)) {
    if ((at > 0 && ident(text[at - 1])) || (at + 4 < text.size() && ident(text[at + 4]))) continue;
    std::size_t i = skip_space(at + 4);
    if (i >= text.size() || text[i] != '{') continue;
    const std::size_t close = text.find('}', i);
    std::size_t n = text.find("name", i);
    if (n == std::string::npos || (close != std::string::npos && n > close) || ident(text[n - 1]) ||
        (n + 4 < text.size() && ident(text[n + 4])))
      continue;
    i = skip_space(n + 4);
    if (i >= text.size() || text[i] != '"') continue;
    const std::size_t q = text.find('"', i + 1);
    if (q == std::string::npos) continue;
    const std::string name = text.substr(i + 1, q - i - 1);
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
    const fs::path target = fs::path(name).is_absolute() ? fs::path(name) : fs::path(path).parent_path() / name;
    const std::string t = fs::absolute(target).lexically_normal().string();
    const std::string where = path + ":" + std::to_string(line);
    std::error_code ec;
    if (!fs::is_regular_file(t, ec))
      throw Error(where + ": File '" + name + "' not found (" + t + "); files: " + chain_text(stack, t));
    if (std::find(stack.begin(), stack.end(), t) != stack.end()) throw Error(where + ": File cycle: " + chain_text(stack, t));
    stack.push_back(t);
    check_file_nodes(t, file_text(t), stack, depth + 1);
    stack.pop_back();
  }
}

// The file an Inline names, read and hung below its node (a missing file or a cycle refused).
template <class InlineNode>
void resolve_one(InlineNode* inl, const std::string& url_in, const std::string& path, std::vector<std::string>& stack) {
  std::string url = url_in;
  if (url.rfind("file://", 0) == 0) url.erase(0, 7);
  const fs::path target = fs::path(url).is_absolute() ? fs::path(url) : fs::path(path).parent_path() / url;
  const std::string t = fs::absolute(target).lexically_normal().string();
  const int line = line_of(path, "\"" + url_in + "\"");
  const std::string where = path + (line > 0 ? ":" + std::to_string(line) : "");
  std::error_code ec;
  if (!fs::is_regular_file(t, ec)) throw Error(where + ": Inline '" + url + "' not found (" + t + "); files: " + chain_text(stack, t));
  if (std::find(stack.begin(), stack.end(), t) != stack.end()) throw Error(where + ": Inline cycle: " + chain_text(stack, t));
  const std::shared_ptr<const Document> child = read_document_in(t, stack);
  // The child document stays alive through the node's reference to its root.
  inl->setChildData(child->root);
}

// Reads every Inline (VRML97) and WWWInline (VRML 1.0) of `root` (a file just read) and hangs it
// below its node.
void resolve_inlines(SoNode* root, const std::string& path, std::vector<std::string>& stack) {
  for (const SoType type : {SoVRMLInline::getClassTypeId(), SoWWWInline::getClassTypeId()}) {
    SoSearchAction search;
    search.setType(type);
    search.setInterest(SoSearchAction::ALL);
    search.setSearchingAll(TRUE);
    search.apply(root);
    const SoPathList& paths = search.getPaths();
    std::set<SoNode*> seen;
    for (int i = 0; i < paths.getLength(); ++i) {
      SoNode* node = paths[i]->getTail();
      if (!seen.insert(node).second) continue;
      if (type == SoVRMLInline::getClassTypeId()) {
        auto* inl = static_cast<SoVRMLInline*>(node);
        if (inl->url.getNum() > 0) resolve_one(inl, inl->url[0].getString(), path, stack);
      } else {
        auto* inl = static_cast<SoWWWInline*>(node);
        const std::string name = inl->name.getValue().getString();
        if (!name.empty() && name != "<Undefined file>") resolve_one(inl, name, path, stack);
      }
    }
  }
}

std::shared_ptr<const Document> read_document_in(const std::string& path_in, std::vector<std::string>& stack) {
  const std::string path = fs::absolute(path_in).lexically_normal().string();
  std::error_code ec;
  const fs::file_time_type mtime = fs::last_write_time(path, ec);
  if (ec) throw Error(path + ": no such file");
  auto it = cache().find(path);
  if (it != cache().end() && it->second.mtime == mtime) return it->second.document;
  check_mesh_file(path);
  std::string text = file_text(path);
  ReadContext ctx;
  ctx.path = &path;
  // Headerless part files (OpenHRP's PA10) are VRML97.
  if (text.rfind("#VRML", 0) != 0 && text.rfind("#Inventor", 0) != 0) {
    text = "#VRML V2.0 utf8\n" + text;
    ctx.line_offset = 1;
  }
  ctx.text = &text;
  {
    std::vector<std::string> files = stack;
    files.push_back(path);
    check_file_nodes(path, text, files, 0);
  }
  SoInput in;
  in.setBuffer(text.data(), text.size());
  ctx.input = &in;
  // File {} (Inventor) is read by Coin itself, relative to the including file's folder.
  const std::string dir = fs::path(path).parent_path().string();
  SoInput::addDirectoryFirst(dir.c_str());
  ReadContext* outer = current_read;
  current_read = &ctx;
  SoSeparator* root = SoDB::readAll(&in);
  current_read = outer;
  SoInput::removeDirectory(dir.c_str());
  if (root) root->ref();
  if (!ctx.errors.empty() || !root) {
    if (root) root->unref();
    throw Error(ctx.errors.empty() ? path + ": not a VRML or Inventor file Coin can read" : ctx.errors.front());
  }
  auto doc = std::make_shared<Document>();
  doc->path = path;
  doc->root = root;
  stack.push_back(path);
  resolve_inlines(root, path, stack);
  stack.pop_back();
  cache()[path] = {mtime, doc};
  return doc;
}

// ---- Triangles -------------------------------------------------------------------------------

struct Collect {
  std::string target;
  SoNode* found = nullptr;
  bool active = false, done = false;
  Eigen::Matrix4d node_inverse = Eigen::Matrix4d::Identity();
  bool have_matrix = false;  // the last model matrix seen, and what it gives
  SbMatrix last_model;
  Eigen::Matrix4d M;
  Eigen::Matrix3d N;
  // Choreonoid's Surface: its body holds the visual shapes; with `collision` set, the shapes of
  // its collision field are taken instead (each with its pose in the node's frame).
  bool collision = false;
  std::vector<std::pair<Eigen::Matrix4d, SoNode*>> surfaces;
  // Triangles by colour: key rgba + own flag.
  std::map<std::array<float, 5>, std::size_t> group_of;
  struct Group {
    std::array<float, 5> key;
    std::vector<Eigen::Vector3f> p, n;
  };
  std::vector<Group> groups;
  // A face set whose vertices are not there (Coin reads past its coordinates, SIGSEGV): what is
  // wrong, and the traversal stops.
  std::string bad;
};

// Whether the face set `node` stays inside the `coordinates` it has; the message if not.
std::string face_set_error(const SoNode* node, int coordinates) {
  if (node->isOfType(SoFaceSet::getClassTypeId())) {
    const auto* f = static_cast<const SoFaceSet*>(node);
    long used = f->startIndex.getValue();
    for (int i = 0; i < f->numVertices.getNum(); ++i) {
      const int k = f->numVertices[i];
      if (k == -1) return used <= coordinates ? "" : "FaceSet: startIndex beyond its " + std::to_string(coordinates) + " coordinates";
      if (k < 0) return "FaceSet: numVertices holds " + std::to_string(k);
      used += k;
    }
    if (f->startIndex.getValue() < 0 || used > coordinates)
      return "FaceSet: its faces use " + std::to_string(used) + " vertices, the coordinates hold " + std::to_string(coordinates);
  } else if (node->isOfType(SoVRMLIndexedFaceSet::getClassTypeId())) {
    // VRML97's own coordinates, colours and normals, each against its index list.
    const auto* f = static_cast<const SoVRMLIndexedFaceSet*>(node);
    auto check = [](const SoMFInt32& index, int count, const char* what) -> std::string {
      for (int i = 0; i < index.getNum(); ++i)
        if (index[i] < -1 || index[i] >= count)
          return std::string("IndexedFaceSet: ") + what + " " + std::to_string(index[i]) + " outside its " + std::to_string(count) + " values";
      return "";
    };
    const auto* coord = static_cast<const SoVRMLCoordinate*>(f->coord.getValue());
    std::string e = check(f->coordIndex, coord ? coord->point.getNum() : 0, "coordIndex");
    const auto* color = static_cast<const SoVRMLColor*>(f->color.getValue());
    if (e.empty() && color)
      e = f->colorIndex.getNum() > 0 ? check(f->colorIndex, color->color.getNum(), "colorIndex")
                                     : check(f->coordIndex, f->colorPerVertex.getValue() ? color->color.getNum() : 1 << 30, "coordIndex (as colour index)");
    const auto* normal = static_cast<const SoVRMLNormal*>(f->normal.getValue());
    if (e.empty() && normal)
      e = f->normalIndex.getNum() > 0 ? check(f->normalIndex, normal->vector.getNum(), "normalIndex")
                                      : check(f->coordIndex, f->normalPerVertex.getValue() ? normal->vector.getNum() : 1 << 30, "coordIndex (as normal index)");
    return e;
  } else if (node->isOfType(SoIndexedFaceSet::getClassTypeId())) {
    const auto* f = static_cast<const SoIndexedFaceSet*>(node);
    for (int i = 0; i < f->coordIndex.getNum(); ++i)
      if (f->coordIndex[i] < -1 || f->coordIndex[i] >= coordinates)
        return "IndexedFaceSet: coordIndex " + std::to_string(f->coordIndex[i]) + " outside its " + std::to_string(coordinates) +
               " coordinates";
  }
  return "";
}

// A triangle corner (position, normal) as a key: corners equal in both are one vertex.
using Corner = std::array<float, 6>;
struct CornerHash {
  std::size_t operator()(const Corner& c) const {
    std::uint32_t bits[6];
    std::memcpy(bits, c.data(), sizeof bits);
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the six words
    for (std::uint32_t b : bits) h = (h ^ b) * 1099511628211ull;
    return static_cast<std::size_t>(h);
  }
};

bool is_default_material(const SbColor& d) {
  return std::abs(d[0] - 0.8f) < 1e-6f && std::abs(d[1] - 0.8f) < 1e-6f && std::abs(d[2] - 0.8f) < 1e-6f;
}

SoCallbackAction::Response pre_node(void* data, SoCallbackAction* action, const SoNode* node) {
  auto* c = static_cast<Collect*>(data);
  if (c->done) return SoCallbackAction::PRUNE;
  SoNode* n = const_cast<SoNode*>(node);
  // Inventor's face sets take the coordinates of the traversal state (a vertexProperty of their
  // own is not checked here).
  if (node->isOfType(SoVRMLIndexedFaceSet::getClassTypeId())) {
    c->bad = face_set_error(node, 0);
    if (!c->bad.empty()) return SoCallbackAction::ABORT;
  } else if (node->isOfType(SoFaceSet::getClassTypeId()) || node->isOfType(SoIndexedFaceSet::getClassTypeId())) {
    const auto* shape = static_cast<const SoVertexShape*>(node);
    if (!shape->vertexProperty.getValue()) {
      c->bad = face_set_error(node, action->getNumCoordinates());
      if (!c->bad.empty()) return SoCallbackAction::ABORT;
    }
  }
  if (!c->found && !c->target.empty() && def_name(n) == c->target) {
    c->found = n;
    c->active = true;
    const Eigen::Matrix4d M = to_eigen(action->getModelMatrix()) * local_matrix(n);
    c->node_inverse = M.inverse();
    c->have_matrix = false;
    return SoCallbackAction::CONTINUE;
  }
  if (c->active && !c->target.empty() && proto_name(n) == "Joint") return SoCallbackAction::PRUNE;
  if (c->active && c->collision && proto_name(n) == "Surface") {
    c->surfaces.emplace_back(c->node_inverse * to_eigen(action->getModelMatrix()) * local_matrix(n), n);
    return SoCallbackAction::PRUNE;
  }
  return SoCallbackAction::CONTINUE;
}

SoCallbackAction::Response post_node(void* data, SoCallbackAction*, const SoNode* node) {
  auto* c = static_cast<Collect*>(data);
  if (c->found == node) {
    c->active = false;
    c->done = true;
  }
  return SoCallbackAction::CONTINUE;
}

void triangle(void* data, SoCallbackAction* action, const SoPrimitiveVertex* v1, const SoPrimitiveVertex* v2,
              const SoPrimitiveVertex* v3) {
  auto* c = static_cast<Collect*>(data);
  if (!c->active) return;
  // The transforms change from shape to shape, not from triangle to triangle.
  const SbMatrix& model = action->getModelMatrix();
  if (!c->have_matrix || !(model == c->last_model)) {
    c->last_model = model;
    c->have_matrix = true;
    c->M = c->node_inverse * to_eigen(model);
    c->N = c->M.topLeftCorner<3, 3>().inverse().transpose();
  }
  const Eigen::Matrix4d& M = c->M;
  const Eigen::Matrix3d& N = c->N;
  SbColor ambient, diffuse, specular, emission;
  float shininess = 0, transparency = 0;
  action->getMaterial(ambient, diffuse, specular, emission, shininess, transparency, v1->getMaterialIndex());
  const bool own = !is_default_material(diffuse);
  const std::array<float, 5> key{diffuse[0], diffuse[1], diffuse[2], 1 - transparency, own ? 1.0f : 0.0f};
  const auto [it, added] = c->group_of.emplace(key, c->groups.size());
  if (added) c->groups.push_back({key, {}, {}});
  Collect::Group& g = c->groups[it->second];
  for (const SoPrimitiveVertex* v : {v1, v2, v3}) {
    const SbVec3f& p = v->getPoint();
    const SbVec3f& n = v->getNormal();
    const Eigen::Vector4d pw = M * Eigen::Vector4d(p[0], p[1], p[2], 1);
    Eigen::Vector3d nw = N * Eigen::Vector3d(n[0], n[1], n[2]);
    const double len = nw.norm();
    nw = len > 1e-20 ? Eigen::Vector3d(nw / len) : Eigen::Vector3d::UnitZ();
    g.p.push_back(pw.head<3>().cast<float>());
    g.n.push_back(nw.cast<float>());
  }
}

}  // namespace

std::recursive_mutex& coin_mutex() {
  static std::recursive_mutex m;
  return m;
}

Document::~Document() {
  std::lock_guard<std::recursive_mutex> lock(coin_mutex());
  if (root) root->unref();
}

std::shared_ptr<const Document> read_document(const std::string& path) {
  std::lock_guard<std::recursive_mutex> lock(coin_mutex());
  init_coin();
  std::vector<std::string> stack;
  return read_document_in(path, stack);
}

void clear_document_cache() {
  std::lock_guard<std::recursive_mutex> lock(coin_mutex());
  cache().clear();
}

io::MeshData read_triangles(const std::string& path, const std::string& node) {
  const std::shared_ptr<const Document> doc = read_document(path);
  std::lock_guard<std::recursive_mutex> lock(coin_mutex());
  Collect c;
  c.target = node;
  // NODE@collision: the collision shapes of the Surfaces under NODE (and its shapes outside them).
  const std::string suffix = "@collision";
  if (c.target.size() > suffix.size() && c.target.compare(c.target.size() - suffix.size(), suffix.size(), suffix) == 0) {
    c.target.resize(c.target.size() - suffix.size());
    c.collision = true;
  }
  c.active = node.empty();
  SoCallbackAction action;
  action.addPreCallback(SoNode::getClassTypeId(), pre_node, &c);
  action.addPostCallback(SoNode::getClassTypeId(), post_node, &c);
  action.addTriangleCallback(SoNode::getClassTypeId(), triangle, &c);
  action.apply(doc->root);
  if (!c.bad.empty()) throw Error(doc->path + ": " + c.bad);
  if (!node.empty() && !c.found) throw Error(doc->path + ": no node named '" + c.target + "' (DEF " + c.target + ")");
  for (const auto& [X, surface] : c.surfaces) {
    SoProtoInstance* p = SoProtoInstance::findProtoInstance(surface);
    SoField* f = p ? p->getField("collision") : nullptr;
    if (!f || !f->isOfType(SoMFNode::getClassTypeId())) continue;
    // The collision shapes below the Surface's pose, traversed on their own.
    SoSeparator* sep = new SoSeparator;
    sep->ref();
    auto* m = new SoMatrixTransform;
    SbMatrix sb;
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) sb[k][r] = static_cast<float>(X(r, k));
    m->matrix.setValue(sb);
    sep->addChild(m);
    auto* nodes = static_cast<SoMFNode*>(f);
    for (int i = 0; i < nodes->getNum(); ++i)
      if ((*nodes)[i]) sep->addChild((*nodes)[i]);
    c.target.clear();
    c.collision = false;
    c.active = true;
    c.done = false;
    c.have_matrix = false;
    c.node_inverse.setIdentity();
    SoCallbackAction sub;
    sub.addTriangleCallback(SoNode::getClassTypeId(), triangle, &c);
    sub.apply(sep);
    sep->unref();
  }
  io::MeshData mesh;
  for (const Collect::Group& g : c.groups) {
    io::MeshData::Part part;
    part.first_index = static_cast<std::uint32_t>(mesh.indices.size());
    part.has_color = g.key[4] > 0.5f;
    part.color = Eigen::Vector4f(g.key[0], g.key[1], g.key[2], g.key[3]);
    part.transparent = g.key[3] < 0.999f;
    const Eigen::Vector4f rgba = part.has_color ? part.color : Eigen::Vector4f(1, 1, 1, 1);
    // Corners that agree in position and normal are one vertex.
    std::unordered_map<Corner, std::uint32_t, CornerHash> weld;
    weld.reserve(g.p.size());
    for (std::size_t i = 0; i < g.p.size(); ++i) {
      const Corner key{g.p[i].x() + 0.0f, g.p[i].y() + 0.0f, g.p[i].z() + 0.0f, g.n[i].x(), g.n[i].y(), g.n[i].z()};
      const auto [it, added] = weld.emplace(key, static_cast<std::uint32_t>(mesh.positions.size()));
      if (added) {
        mesh.positions.push_back(g.p[i]);
        mesh.normals.push_back(g.n[i]);
        mesh.colors.push_back(rgba);
      }
      mesh.indices.push_back(it->second);
    }
    part.index_count = static_cast<std::uint32_t>(mesh.indices.size()) - part.first_index;
    mesh.parts.push_back(part);
  }
  return mesh;
}

std::vector<NodeInfo> node_tree(const std::string& path) {
  const std::shared_ptr<const Document> doc = read_document(path);
  std::lock_guard<std::recursive_mutex> lock(coin_mutex());
  struct State {
    std::vector<NodeInfo> nodes;
    std::vector<std::size_t> stack;          // indices into nodes of the named nodes open
    std::vector<const SoNode*> open_nodes;   // their nodes
    std::set<const SoNode*> listed;
  } s;
  SoCallbackAction action;
  action.addPreCallback(
      SoNode::getClassTypeId(),
      [](void* data, SoCallbackAction* a, const SoNode* node) {
        auto* st = static_cast<State*>(data);
        SoNode* n = const_cast<SoNode*>(node);
        const std::string name = def_name(n);
        if (name.empty() || st->listed.count(node)) return SoCallbackAction::CONTINUE;
        st->listed.insert(node);
        NodeInfo info;
        info.name = name;
        const std::string proto = proto_name(n);
        info.type = proto.empty() ? node->getTypeId().getName().getString() : proto;
        info.depth = static_cast<int>(st->stack.size());
        info.X_file_node.matrix() = to_eigen(a->getModelMatrix()) * local_matrix(n);
        st->nodes.push_back(info);
        st->stack.push_back(st->nodes.size() - 1);
        st->open_nodes.push_back(node);
        return SoCallbackAction::CONTINUE;
      },
      &s);
  action.addPostCallback(
      SoNode::getClassTypeId(),
      [](void* data, SoCallbackAction*, const SoNode* node) {
        auto* st = static_cast<State*>(data);
        if (!st->open_nodes.empty() && st->open_nodes.back() == node) {
          st->open_nodes.pop_back();
          st->stack.pop_back();
        }
        return SoCallbackAction::CONTINUE;
      },
      &s);
  action.addTriangleCallback(
      SoNode::getClassTypeId(),
      [](void* data, SoCallbackAction* a, const SoPrimitiveVertex* v1, const SoPrimitiveVertex* v2,
         const SoPrimitiveVertex* v3) {
        auto* st = static_cast<State*>(data);
        const Eigen::Matrix4d M = to_eigen(a->getModelMatrix());
        for (std::size_t i : st->stack) {
          ++st->nodes[i].triangles;
          for (const SoPrimitiveVertex* v : {v1, v2, v3}) {
            const SbVec3f& p = v->getPoint();
            st->nodes[i].bounds.extend((M * Eigen::Vector4d(p[0], p[1], p[2], 1)).head<3>());
          }
        }
      },
      &s);
  action.apply(doc->root);
  return s.nodes;
}

Eigen::Matrix4d local_matrix(SoNode* node) {
  if (node && node->isOfType(SoVRMLTransform::getClassTypeId())) {
    auto* t = static_cast<SoVRMLTransform*>(node);
    SbMatrix m;
    m.setTransform(t->translation.getValue(), t->rotation.getValue(), t->scale.getValue(),
                   t->scaleOrientation.getValue(), t->center.getValue());
    return to_eigen(m);
  }
  return Eigen::Matrix4d::Identity();
}

std::string proto_name(SoNode* node) {
  if (!node) return "";
  SoProtoInstance* p = SoProtoInstance::findProtoInstance(node);
  return p ? p->getProtoName().getString() : "";
}

std::string def_name(SoNode* node) {
  if (!node) return "";
  if (SoProtoInstance* p = SoProtoInstance::findProtoInstance(node)) {
    const std::string n = p->getName().getString();
    if (!n.empty()) return n;
  }
  return node->getName().getString();
}

std::vector<SoNode*> children(SoNode* node) {
  std::vector<SoNode*> out;
  if (!node) return out;
  if (node->isOfType(SoVRMLInline::getClassTypeId())) {
    if (SoNode* c = static_cast<SoVRMLInline*>(node)->getChildData()) out.push_back(c);
    return out;
  }
  if (node->isOfType(SoWWWInline::getClassTypeId())) {
    if (SoNode* c = static_cast<SoWWWInline*>(node)->getChildData()) out.push_back(c);
    return out;
  }
  if (node->isOfType(SoGroup::getClassTypeId())) {
    auto* g = static_cast<SoGroup*>(node);
    for (int i = 0; i < g->getNumChildren(); ++i) out.push_back(g->getChild(i));
  }
  return out;
}

int line_of(const std::string& path, const std::string& needle) {
  std::string text;
  try {
    text = file_text(path);
  } catch (const Error&) {
    return 0;
  }
  const std::size_t at = text.find(needle);
  if (at == std::string::npos) return 0;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}

}  // namespace klimt::cad
