// The scene-graph reader on Coin3D (VRML97, VRML 1.0, Open Inventor V1/V2), internal to klimt.
// What it adds to Coin's own parser: Inline and File {} references read by klimt (relative to the
// including file, each file with its own DEF scope, cycles refused with the chain of files),
// headerless part files (read as VRML97, as OpenHRP's), gzip-compressed files, syntax errors as
// `FILE:LINE:COLUMN: message`, and one lock around Coin (it is not thread safe).
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "io/mesh_file.hpp"

class SoNode;

namespace klimt::cad {

/// Coin may be used by one thread at a time; every function here takes this lock itself. Code
/// that walks a Document's nodes holds it too.
std::recursive_mutex& coin_mutex();

/// A read file: its root node (referenced while the Document lives) and its text.
struct Document {
  std::string path;
  SoNode* root = nullptr;
  Document() = default;
  Document(const Document&) = delete;
  Document& operator=(const Document&) = delete;
  ~Document();
};

/// Reads a scene graph file (cached by path and modification time). Throws klimt::Error.
std::shared_ptr<const Document> read_document(const std::string& path);
/// Forgets the cached documents (benchmarks time the reading itself).
void clear_document_cache();

/// The triangles of the whole file, or of the node DEF'd `node` in its own frame (the frame its
/// children are given in), without OpenHRP Joint nodes below it; unscaled.
io::MeshData read_triangles(const std::string& path, const std::string& node);

/// One named (DEF) node of a file, for `klimt import` without a map.
struct NodeInfo {
  std::string name, type;  ///< DEF name; Coin's type (VRMLTransform, Separator, ...) or the PROTO's name
  int depth = 0;           ///< among the named nodes
  Eigen::Isometry3d X_file_node = Eigen::Isometry3d::Identity();  ///< its own frame in the file's
  std::size_t triangles = 0;
  Eigen::AlignedBox3d bounds;  ///< in the file's frame; empty without triangles
};
/// Every DEF'd node in traversal order (a node met twice through USE is listed once).
std::vector<NodeInfo> node_tree(const std::string& path);

/// The local transformation of a node (a Transform's matrix, identity for a group), rigid part.
Eigen::Matrix4d local_matrix(SoNode* node);

/// The PROTO name of a node that is the root of a PROTO instance, else "".
std::string proto_name(SoNode* node);
/// The DEF name of a node (of its PROTO instance where it is one's root).
std::string def_name(SoNode* node);
/// The children of a group, of an Inline (the file it read) and of a PROTO instance's root.
std::vector<SoNode*> children(SoNode* node);

/// The 1-based line of `needle` in the file's text (0 when not found), for located messages.
int line_of(const std::string& path, const std::string& needle);

}  // namespace klimt::cad
