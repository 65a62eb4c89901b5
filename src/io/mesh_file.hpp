// The one mesh loader of klimt: every mesh file (STL, OBJ, DAE, glTF, PLY, X3D ... through assimp;
// VRML97, VRML 1.0 and Open Inventor through Coin3D, src/cad) is read here into plain triangles,
// which the renderer (render/mesh.cpp), the simulator's colliders (src/sim/shapes.cpp), `klimt
// check` and the mass properties of `klimt import` all take. Internal to klimt (target klimt::core).
//
// A reference `FILE.wrl#NODE` (any CAD scene graph) is the geometry of the node DEF'd NODE, in the
// file's frame (every transform above the node applied), without the OpenHRP `Joint` nodes below it
// (they are links of their own).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace klimt::io {

/// Triangles with one vertex array; one part per material, in the order the materials appear.
struct MeshData {
  struct Part {
    std::uint32_t first_index = 0, index_count = 0;
    bool has_color = false;       ///< the file gives this part a colour of its own
    bool vertex_colors = false;   ///< colours per vertex (in `colors`)
    Eigen::Vector4f color{1, 1, 1, 1};  ///< when has_color
    float specular = 0.3f, shininess = 48.0f;
    bool transparent = false;     ///< the material's opacity is below 1
  };
  std::vector<Eigen::Vector3f> positions, normals;  ///< scaled; normals unit length
  std::vector<Eigen::Vector4f> colors;              ///< rgba per vertex (white where none)
  std::vector<std::uint32_t> indices;               ///< three per triangle, counter-clockwise outside
  std::vector<Part> parts;
  std::size_t triangles() const { return indices.size() / 3; }
};

/// Splits "FILE#NODE" into the file and the node name (empty when there is none). A '#' only
/// counts for the scene-graph formats (is_scene_graph_file of the part before it).
std::pair<std::string, std::string> split_mesh_reference(const std::string& reference);

/// True for the formats Coin3D reads: .wrl, .wrz, .vrml, .iv (also .wrl.gz, .iv.gz).
bool is_scene_graph_file(const std::string& path);

/// Reads a mesh file (or FILE#NODE) and applies `scale` per axis; a negative product mirrors and
/// the triangles' winding is turned so that they stay counter-clockwise from outside. Collada
/// files are read as ROS tools read them (the file's up axis ignored). Checks the file first
/// (check_mesh_file). Throws klimt::Error naming the file.
MeshData read_mesh_file(const std::string& reference, const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

/// Volume, centre of mass and inertia about the centre of mass (in the mesh frame) of the solid a
/// closed, consistently oriented mesh bounds, at `density` (kg/m^3), by the divergence theorem
/// over its triangles (signed tetrahedra from the origin; Mirtich 1996, Eberly 2002).
struct SolidProperties {
  double volume = 0, mass = 0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< about com
};
SolidProperties solid_properties(const MeshData& mesh, double density);

/// True when every edge of the welded mesh (vertices joined by position) is used exactly once in
/// each direction: a closed, consistently oriented surface.
bool is_closed(const MeshData& mesh);

}  // namespace klimt::io
