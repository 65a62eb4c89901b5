// Convex pieces of mesh colliders and their cache (decompose.hpp).
#include "sim/decompose.hpp"

#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <HACD/hacdHACD.h>
#include <LinearMath/btConvexHullComputer.h>
#include <meshoptimizer.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "io/mesh_file.hpp"
#include "klimt/error.hpp"

namespace klimt::sim {
namespace {

namespace fs = std::filesystem;

// ---- geometry ---------------------------------------------------------------------------------

// The mesh with its corners joined by position: the loader keeps one vertex per normal, which
// would cut every sharp edge and leave HACD a heap of separate faces.
struct Welded {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<long, 3>> triangles;
};

Welded weld(const io::MeshData& mesh) {
  Welded w;
  std::map<std::array<float, 3>, long> index;
  std::vector<long> id(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3f& p = mesh.positions[i];
    const auto [it, fresh] = index.emplace(std::array<float, 3>{p.x() + 0.0f, p.y() + 0.0f, p.z() + 0.0f},
                                           static_cast<long>(w.points.size()));
    if (fresh) w.points.push_back(p.cast<double>());
    id[i] = it->second;
  }
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const std::array<long, 3> tri{id[mesh.indices[t]], id[mesh.indices[t + 1]], id[mesh.indices[t + 2]]};
    if (tri[0] != tri[1] && tri[1] != tri[2] && tri[2] != tri[0]) w.triangles.push_back(tri);
  }
  return w;
}

// Fewer triangles for HACD, on the same vertices (edge collapses move none): the pieces' hulls are
// still made of the mesh's own points.
Welded simplified(const Welded& w, const DecomposeParams& params) {
  if (static_cast<long>(w.triangles.size()) <= params.max_triangles) return w;
  std::vector<float> positions;
  positions.reserve(w.points.size() * 3);
  for (const Eigen::Vector3d& p : w.points)
    for (int k = 0; k < 3; ++k) positions.push_back(static_cast<float>(p[k]));
  std::vector<unsigned> indices;
  indices.reserve(w.triangles.size() * 3);
  for (const auto& t : w.triangles)
    for (long v : t) indices.push_back(static_cast<unsigned>(v));
  std::vector<unsigned> out(indices.size());
  out.resize(meshopt_simplify(out.data(), indices.data(), indices.size(), positions.data(), w.points.size(),
                              3 * sizeof(float), static_cast<std::size_t>(params.max_triangles) * 3,
                              static_cast<float>(params.simplify_error)));
  // Only the vertices still used, renumbered.
  Welded s;
  std::vector<long> id(w.points.size(), -1);
  for (std::size_t i = 0; i + 2 < out.size(); i += 3) {
    std::array<long, 3> t;
    for (int k = 0; k < 3; ++k) {
      long& n = id[out[i + k]];
      if (n < 0) n = static_cast<long>(s.points.size()), s.points.push_back(w.points[out[i + k]]);
      t[k] = n;
    }
    s.triangles.push_back(t);
  }
  return s.triangles.size() >= 4 ? s : w;
}

// The volume enclosed by closed triangles (divergence theorem; signed tetrahedra from a point
// inside the bounding box, which keeps the sum well conditioned).
double enclosed_volume(const Welded& w) {
  Eigen::Vector3d lo = w.points[0], hi = w.points[0];
  for (const Eigen::Vector3d& p : w.points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector3d c = (lo + hi) / 2;
  double v = 0;
  for (const auto& t : w.triangles)
    v += (w.points[t[0]] - c).dot((w.points[t[1]] - c).cross(w.points[t[2]] - c)) / 6;
  return v;
}

// True when every edge is used once in each direction: a closed, consistently oriented surface,
// the only kind whose enclosed volume means something.
bool closed(const Welded& w) {
  std::map<std::pair<long, long>, int> edges;
  for (const auto& t : w.triangles)
    for (int k = 0; k < 3; ++k)
      if (++edges[{t[k], t[(k + 1) % 3]}] > 1) return false;
  for (const auto& [e, n] : edges)
    if (!edges.count({e.second, e.first})) return false;
  return !edges.empty();
}

// The volume of the convex hull of `points` (0 when they are flat).
double hull_volume(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) return 0;
  btConvexHullComputer hull;
  hull.compute(points[0].data(), static_cast<int>(sizeof(Eigen::Vector3d)), static_cast<int>(points.size()), 0, 0);
  if (hull.vertices.size() < 4) return 0;
  btVector3 c(0, 0, 0);
  for (int i = 0; i < hull.vertices.size(); ++i) c += hull.vertices[i];
  c /= static_cast<btScalar>(hull.vertices.size());
  double v = 0;
  for (int f = 0; f < hull.faces.size(); ++f) {
    const btConvexHullComputer::Edge* first = &hull.edges[hull.faces[f]];
    const btVector3& a = hull.vertices[first->getSourceVertex()];
    for (const btConvexHullComputer::Edge* e = first->getNextEdgeOfFace(); e->getTargetVertex() != first->getSourceVertex();
         e = e->getNextEdgeOfFace()) {
      const btVector3& b = hull.vertices[e->getSourceVertex()];
      const btVector3& d = hull.vertices[e->getTargetVertex()];
      v += (a - c).dot((b - c).cross(d - c)) / 6;
    }
  }
  return std::abs(v);
}

// The hull of every point reduced to its extreme points in Bullet's 42 sample directions (and the
// shape's own): contact queries stay cheap. The shape's margin is 0 while it is sampled, or
// Bullet's default 0.04 m would be baked into the points (a 0.1 m cube came out 0.176 m wide).
std::vector<Eigen::Vector3d> reduced_hull(const std::vector<Eigen::Vector3d>& points) {
  std::vector<btVector3> bt;
  bt.reserve(points.size());
  for (const Eigen::Vector3d& p : points) bt.emplace_back(p.x(), p.y(), p.z());
  btConvexHullShape full(&bt[0].x(), static_cast<int>(bt.size()), sizeof(btVector3));
  full.setMargin(0);
  btShapeHull hull(&full);
  hull.buildHull(0);
  std::vector<Eigen::Vector3d> out;
  out.reserve(hull.numVertices());
  for (int i = 0; i < hull.numVertices(); ++i) {
    const btVector3& p = hull.getVertexPointer()[i];
    out.emplace_back(p.x(), p.y(), p.z());
  }
  return out;
}

// HACD's pieces of a closed mesh. HACD scales the mesh to a bounding-box diagonal of
// 2 * GetScaleFactor() (2000) before it measures concavity, hence the factor on the distances.
std::vector<ConvexPiece> hacd_pieces(const Welded& w, const DecomposeParams& params) {
  std::vector<HACD::Vec3<HACD::Real>> points;
  points.reserve(w.points.size());
  for (const Eigen::Vector3d& p : w.points) points.emplace_back(p.x(), p.y(), p.z());
  std::vector<HACD::Vec3<long>> triangles;
  triangles.reserve(w.triangles.size());
  for (const auto& t : w.triangles) triangles.emplace_back(t[0], t[1], t[2]);

  // HACD keeps state in globals (a cancel flag): one decomposition at a time.
  static std::mutex hacd_mutex;
  const std::lock_guard<std::mutex> lock(hacd_mutex);
  HACD::HACD hacd;
  const double normalized = 2 * hacd.GetScaleFactor();
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(triangles.data());
  hacd.SetNTriangles(triangles.size());
  hacd.SetNClusters(1);  // merge for as long as the concavity allows
  hacd.SetConcavity(params.concavity * normalized);
  hacd.SetConnectDist(params.connect_distance * normalized);
  hacd.SetCompacityWeight(params.compacity_weight);
  hacd.SetVolumeWeight(0);
  hacd.SetNVerticesPerCH(static_cast<std::size_t>(params.hull_vertices));
  hacd.SetAddExtraDistPoints(params.inner_points);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(params.face_points);
  std::vector<ConvexPiece> pieces;
  if (!hacd.Compute()) return pieces;
  // HACD groups the surface's triangles; a group that is flat (a cup's floor, the inside of a
  // wall) has a flat hull, which a falling body passes through. Such a piece is given the
  // thickness `concavity` behind its surface (inside the solid), the error HACD is allowed anyway.
  const std::size_t n = hacd.GetNClusters();
  std::vector<Eigen::Vector3d> normal(n, Eigen::Vector3d::Zero());
  const long* cluster = hacd.GetPartition();
  for (std::size_t t = 0; t < w.triangles.size(); ++t) {
    const auto& tri = w.triangles[t];
    const long c = cluster[t];
    if (c >= 0 && static_cast<std::size_t>(c) < n)
      normal[c] += (w.points[tri[1]] - w.points[tri[0]]).cross(w.points[tri[2]] - w.points[tri[0]]);
  }
  Eigen::Vector3d lo = w.points[0], hi = w.points[0];
  for (const Eigen::Vector3d& p : w.points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const double thickness = params.concavity * (hi - lo).norm();
  for (std::size_t c = 0; c < n; ++c) {
    std::vector<HACD::Vec3<HACD::Real>> hp(hacd.GetNPointsCH(c));
    std::vector<HACD::Vec3<long>> ht(hacd.GetNTrianglesCH(c));
    if (hp.size() < 3 || !hacd.GetCH(c, hp.data(), ht.data())) continue;
    ConvexPiece piece;
    for (const auto& p : hp) piece.points.emplace_back(p.X(), p.Y(), p.Z());
    if (normal[c].norm() > 0) {
      const Eigen::Vector3d u = normal[c].normalized();
      double below = 0, above = 0;
      for (const Eigen::Vector3d& p : piece.points) below = std::min(below, u.dot(p - piece.points[0])), above = std::max(above, u.dot(p - piece.points[0]));
      if (above - below < thickness) {
        const std::size_t k = piece.points.size();
        for (std::size_t i = 0; i < k; ++i) piece.points.push_back(piece.points[i] - (thickness - (above - below)) * u);
      }
    }
    piece.volume = hull_volume(piece.points);
    if (piece.volume > 0) pieces.push_back(std::move(piece));
  }
  return pieces;
}

// ---- the cache --------------------------------------------------------------------------------

std::atomic<long> hits{0}, misses{0}, rejected{0}, written{0};
std::atomic<bool> warned{false};

void warn_once(const std::string& message) {
  if (!warned.exchange(true)) warn(message + "; mesh colliders are not cached in this run");
}

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ull) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

std::string hex(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", x);
  return buf;
}

// Formats whose geometry is all in the one file: their key is the file's size and time. Others
// (glTF's .bin buffers, VRML's Inline, OBJ is fine but its .mtl does not matter) are keyed on
// the triangles read.
bool self_contained(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".stl" || ext == ".dae" || ext == ".obj" || ext == ".ply" || ext == ".glb" || ext == ".off";
}

std::string params_key(const Eigen::Vector3d& scale, MeshCollider mode, const DecomposeParams& p) {
  std::ostringstream s;
  s << "scale " << hex(scale.x()) << ' ' << hex(scale.y()) << ' ' << hex(scale.z()) << '\n'
    << "mode " << (mode == MeshCollider::Hull ? "hull" : "auto") << '\n'
    << "params " << hex(p.concave_below) << ' ' << hex(p.concavity) << ' ' << hex(p.compacity_weight) << ' '
    << p.hull_vertices << ' ' << hex(p.connect_distance) << ' ' << p.face_points << ' ' << p.inner_points << ' ' << p.max_triangles << ' '
    << hex(p.simplify_error) << '\n';
  return s.str();
}

// The key of a self-contained file from its metadata; empty when it cannot be read.
std::string file_key(const std::string& reference, const Eigen::Vector3d& scale, MeshCollider mode,
                     const DecomposeParams& p) {
  const auto [path, node] = io::split_mesh_reference(reference);
  std::error_code ec;
  const fs::path absolute = fs::absolute(path, ec).lexically_normal();
  if (ec) return "";
  const auto size = fs::file_size(absolute, ec);
  if (ec) return "";
  const auto time = fs::last_write_time(absolute, ec);
  if (ec) return "";
  std::ostringstream s;
  s << "klimt colliders 1\nfile " << absolute.string() << (node.empty() ? "" : "#" + node) << '\n'
    << "size " << size << "\nmtime " << time.time_since_epoch().count() << '\n'
    << params_key(scale, mode, p);
  return s.str();
}

// The key of a mesh by its triangles (already scaled).
std::string content_key(const std::string& reference, const io::MeshData& mesh, const Eigen::Vector3d& scale,
                        MeshCollider mode, const DecomposeParams& p) {
  std::uint64_t h = fnv1a(mesh.positions.data(), mesh.positions.size() * sizeof(Eigen::Vector3f));
  h = fnv1a(mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t), h);
  std::ostringstream s;
  std::error_code ec;
  s << "klimt colliders 1\nmesh " << fs::absolute(reference, ec).lexically_normal().string() << '\n'
    << "triangles " << mesh.indices.size() / 3 << " hash " << std::hex << h << std::dec << '\n'
    << params_key(scale, mode, p);
  return s.str();
}

std::string file_for(const std::string& folder, const std::string& key) {
  char name[40];
  std::snprintf(name, sizeof name, "%016llx.bin", static_cast<unsigned long long>(fnv1a(key.data(), key.size())));
  return (fs::path(folder) / name).string();
}

constexpr char kMagic[8] = {'K', 'L', 'M', 'T', 'C', 'O', 'L', '1'};
constexpr std::uint32_t kMaxPieces = 1u << 16, kMaxPoints = 1u << 20;

class Writer {
 public:
  void bytes(const void* p, std::size_t n) { out_.append(static_cast<const char*>(p), n); }
  template <class T>
  void put(T v) { bytes(&v, sizeof v); }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

std::string encode(const std::string& key, const MeshPieces& m) {
  Writer w;
  w.bytes(kMagic, sizeof kMagic);
  w.put(static_cast<std::uint32_t>(key.size()));
  w.bytes(key.data(), key.size());
  w.put(static_cast<std::uint8_t>(m.decomposed));
  w.put(m.mesh_volume);
  w.put(m.hull_volume);
  w.put(static_cast<std::uint32_t>(m.pieces.size()));
  for (const ConvexPiece& piece : m.pieces) {
    w.put(static_cast<std::uint32_t>(piece.points.size()));
    w.put(piece.volume);
    for (const Eigen::Vector3d& p : piece.points) w.put(p.x()), w.put(p.y()), w.put(p.z());
  }
  w.put(fnv1a(w.str().data(), w.str().size()));
  return std::move(w.str());
}

// Reads what `encode` wrote; false for anything else (never trusts a count it has not checked
// against the bytes that are left).
class Reader {
 public:
  explicit Reader(const std::string& data) : data_(data) {}
  bool bytes(void* p, std::size_t n) {
    if (n > data_.size() - at_) return false;
    std::memcpy(p, data_.data() + at_, n);
    at_ += n;
    return true;
  }
  template <class T>
  bool get(T& v) { return bytes(&v, sizeof v); }
  bool finite(double& v) { return get(v) && std::isfinite(v); }
  std::size_t left() const { return data_.size() - at_; }
  std::size_t at() const { return at_; }

 private:
  const std::string& data_;
  std::size_t at_ = 0;
};

bool decode(const std::string& data, const std::string& key, MeshPieces& out) {
  if (data.size() < sizeof kMagic + sizeof(std::uint64_t)) return false;
  std::uint64_t stored = 0;
  std::memcpy(&stored, data.data() + data.size() - sizeof stored, sizeof stored);
  if (stored != fnv1a(data.data(), data.size() - sizeof stored)) return false;
  Reader r(data);
  char magic[sizeof kMagic];
  std::uint32_t key_size = 0;
  if (!r.bytes(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0) return false;
  if (!r.get(key_size) || key_size != key.size() || r.left() < key_size) return false;
  std::string stored_key(key_size, '\0');
  if (!r.bytes(stored_key.data(), key_size) || stored_key != key) return false;
  std::uint8_t decomposed = 0;
  std::uint32_t n_pieces = 0;
  MeshPieces m;
  if (!r.get(decomposed) || decomposed > 1 || !r.finite(m.mesh_volume) || !r.finite(m.hull_volume)) return false;
  if (!r.get(n_pieces) || n_pieces == 0 || n_pieces > kMaxPieces) return false;
  m.decomposed = decomposed == 1;
  m.pieces.resize(n_pieces);
  for (ConvexPiece& piece : m.pieces) {
    std::uint32_t n = 0;
    if (!r.get(n) || n == 0 || n > kMaxPoints || !r.finite(piece.volume) || piece.volume < 0) return false;
    if (r.left() < std::size_t{n} * 3 * sizeof(double) + sizeof stored) return false;
    piece.points.resize(n);
    for (Eigen::Vector3d& p : piece.points)
      if (!r.finite(p.x()) || !r.finite(p.y()) || !r.finite(p.z())) return false;
  }
  if (r.left() != sizeof stored) return false;
  out = std::move(m);
  return true;
}

bool read_file(const std::string& path, std::string& data) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  // An empty or absurdly large file is read as nothing: refused by decode, then written again.
  if (size <= 0 || size > (std::streamoff{1} << 30)) {
    data.clear();
    return true;
  }
  data.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  return static_cast<bool>(in.read(data.data(), size));
}

// Written to a name of its own and renamed into place: readers see the old file or the new one.
void write_file(const std::string& folder, const std::string& path, const std::string& data) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) return warn_once("cannot create the collider cache folder '" + folder + "' (" + ec.message() + ")");
  static std::atomic<unsigned> serial{0};
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(serial++);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (out) out.write(data.data(), static_cast<std::streamsize>(data.size()));
    if (!out || !out.flush()) {
      fs::remove(tmp, ec);
      return warn_once("cannot write the collider cache file '" + tmp + "'");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return warn_once("cannot rename the collider cache file to '" + path + "'");
  }
  ++written;
}

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

}  // namespace

MeshPieces decompose_mesh(const io::MeshData& mesh, MeshCollider mode, const DecomposeParams& params,
                          const std::string& context) {
  const Welded w = weld(mesh);
  if (w.points.size() < 4) throw Error(context + ": the mesh has fewer than 4 vertices");
  MeshPieces out;
  if (mode == MeshCollider::Auto && closed(w)) {
    out.mesh_volume = std::abs(enclosed_volume(w));
    out.hull_volume = hull_volume(w.points);
    if (out.mesh_volume < params.concave_below * out.hull_volume) {
      out.pieces = hacd_pieces(simplified(w, params), params);
      out.decomposed = out.pieces.size() > 1;
      if (!out.decomposed) out.pieces.clear();  // HACD found it convex enough after all
    }
  } else if (mode == MeshCollider::Auto) {
    out.hull_volume = hull_volume(w.points);
  }
  if (out.pieces.empty()) out.pieces.push_back({reduced_hull(w.points), 0.0});
  if (!out.decomposed) out.pieces.front().volume = hull_volume(out.pieces.front().points);
  return out;
}

std::string collider_cache_folder() {
  std::string root = env("KLIMT_CACHE_DIR");
  if (root == "off") return "";
  if (root.empty() && !env("XDG_CACHE_HOME").empty()) root = env("XDG_CACHE_HOME") + "/klimt";
  if (root.empty() && !env("HOME").empty()) root = env("HOME") + "/.cache/klimt";
  return root.empty() ? "" : (fs::path(root) / "colliders").string();
}

std::string collider_cache_file(const std::string& reference, const Eigen::Vector3d& scale, MeshCollider mode,
                                const DecomposeParams& params) {
  const std::string folder = collider_cache_folder();
  const auto [path, node] = io::split_mesh_reference(reference);
  if (folder.empty() || !self_contained(path)) return "";
  const std::string key = file_key(reference, scale, mode, params);
  return key.empty() ? "" : file_for(folder, key);
}

MeshPieces mesh_pieces(const std::string& reference, const Eigen::Vector3d& scale, MeshCollider mode,
                       const DecomposeParams& params, const std::string& context) {
  auto read_mesh = [&] {
    try {
      return io::read_mesh_file(reference, scale);
    } catch (const Error& e) {
      throw Error(context + ": " + e.what());
    }
  };
  const std::string folder = collider_cache_folder();
  const auto [path, node] = io::split_mesh_reference(reference);
  io::MeshData mesh;
  bool have_mesh = false;
  std::string key;
  if (!folder.empty()) {
    if (self_contained(path)) {
      key = file_key(reference, scale, mode, params);
    } else {
      mesh = read_mesh();
      have_mesh = true;
      key = content_key(reference, mesh, scale, mode, params);
    }
  }
  const std::string file = key.empty() ? "" : file_for(folder, key);
  if (!file.empty()) {
    std::string data;
    MeshPieces cached;
    if (read_file(file, data)) {
      if (decode(data, key, cached)) {
        ++hits;
        return cached;
      }
      ++rejected;
    }
  }
  ++misses;
  if (!have_mesh) mesh = read_mesh();
  MeshPieces out = decompose_mesh(mesh, mode, params, context + ": mesh '" + reference + "'");
  if (!file.empty()) write_file(folder, file, encode(key, out));
  return out;
}

ColliderCacheStats collider_cache_stats() { return {hits.load(), misses.load(), rejected.load(), written.load()}; }

}  // namespace klimt::sim
