// Convex pieces of mesh colliders (issue 11). Bullet collides convex shapes well and concave
// triangle meshes poorly (and not at all on moving bodies), so a mesh collider is a set of convex
// hulls: one, the hull of every vertex, for a convex mesh (cheap); several for a concave one (a
// cup, a gripper finger), from Khaled Mamou's HACD as Bullet's extras ship it (libHACD-float64).
//
// A mesh counts as concave when the volume it encloses is below `concave_below` (0.9) of its
// hull's. A convex mesh gives 1 (1.0005 with the rounding of Bullet's hull computer); the UR5's
// wrists (0.93) and shoulder (0.95) are nearly convex and stay one cheap hull; its forearm (0.65),
// the Robotiq's visual fingers (0.41-0.57) and a cup (0.73) are decomposed. Open meshes (no
// enclosed volume to speak of) keep their hull.
//
// Decomposing takes from milliseconds to seconds, so the pieces of a mesh file are cached on
// disk (see mesh_pieces): the second world that loads a file reads its pieces back instead.
// Everything here runs when a world is built, never in a step. Internal to klimt::sim.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "klimt/chain.hpp"

namespace klimt::io {
struct MeshData;
}

namespace klimt::sim {

/// The settings of a decomposition; every one of them is part of the cache key.
struct DecomposeParams {
  /// Concave when the mesh's volume is below this fraction of its convex hull's volume.
  double concave_below = 0.9;
  /// HACD's largest concavity of a piece (the depth of a dent its hull may bridge), as a
  /// fraction of the diagonal of the mesh's bounding box.
  double concavity = 0.02;
  /// HACD's weight of compactness (perimeter^2 / area of a piece) against concavity.
  double compacity_weight = 0.1;
  /// The most vertices of one piece's hull.
  int hull_vertices = 48;
  /// HACD joins parts of the mesh that do not touch when closer than this (fraction of the
  /// diagonal); the mesh is welded by position first, so this only matters for separate shells.
  double connect_distance = 0.015;
  /// Measure concavity at the centres of the triangles too, not only at their corners.
  bool face_points = true;
  /// Measure it also at the surface that lies behind each triangle (a ray cast inwards): without
  /// them the outside of a cup is one convex patch, its hull the whole cup. O(triangles^2).
  bool inner_points = true;
  /// HACD's time grows faster than the square of the triangles (a 1,340-triangle finger took
  /// 9 s): larger meshes are simplified first (meshoptimizer, edge collapses that keep the
  /// original vertices, by at most `simplify_error` of the mesh's extent) towards this count.
  int max_triangles = 400;
  double simplify_error = 0.01;
};

/// One convex piece: the points of its hull, in the mesh frame (scaled), and its volume.
struct ConvexPiece {
  std::vector<Eigen::Vector3d> points;
  double volume = 0;
};

struct MeshPieces {
  /// One piece for a convex mesh or MeshCollider::Hull (its hull reduced to at most 62 extreme
  /// points, as Bullet's btShapeHull does), several for a decomposed concave mesh.
  std::vector<ConvexPiece> pieces;
  double mesh_volume = 0;  ///< enclosed by the mesh (0 when it is open); Auto only
  double hull_volume = 0;  ///< of its convex hull; Auto only
  bool decomposed = false;  ///< the pieces come from HACD
};

/// The pieces of triangles in memory: no file, no cache. Throws klimt::Error naming `context`
/// for fewer than 4 distinct vertices.
MeshPieces decompose_mesh(const io::MeshData& mesh, MeshCollider mode, const DecomposeParams& params,
                          const std::string& context);

/// The pieces of a mesh file (or FILE#NODE) at `scale`, through the cache. The key is the
/// absolute path, the file's size and modification time, the scale, the mode and the parameters;
/// formats whose geometry may sit in other files (glTF buffers, VRML Inline) are keyed on their
/// triangles instead, which are then read every time. A cache file that is unreadable, truncated,
/// corrupt or for another key is ignored and written again; files are written to a temporary name
/// and renamed, so a reader never sees half of one. Throws klimt::Error naming `context`.
MeshPieces mesh_pieces(const std::string& reference, const Eigen::Vector3d& scale, MeshCollider mode,
                       const DecomposeParams& params, const std::string& context);

/// The cache folder: $KLIMT_CACHE_DIR/colliders, else $XDG_CACHE_HOME/klimt/colliders, else
/// $HOME/.cache/klimt/colliders; empty (no cache) when KLIMT_CACHE_DIR is "off" or nothing is set.
/// Read at every call. A folder that cannot be written leaves the run without a cache (one
/// warning per process).
std::string collider_cache_folder();

/// What the cache did since the process started (tests and benchmarks read it).
struct ColliderCacheStats {
  long hits = 0;      ///< pieces read back from a cache file
  long misses = 0;    ///< computed (no file, or one that was refused)
  long rejected = 0;  ///< cache files refused: corrupt, truncated, another key
  long written = 0;   ///< cache files written
};
ColliderCacheStats collider_cache_stats();

/// The cache file `mesh_pieces` uses for these arguments (empty without a cache); for tests.
std::string collider_cache_file(const std::string& reference, const Eigen::Vector3d& scale, MeshCollider mode,
                                const DecomposeParams& params);

}  // namespace klimt::sim
