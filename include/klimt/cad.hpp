// CAD models into chains (issue 12): VRML97, VRML 1.0 and Open Inventor scene graphs (read with
// Coin3D), and the robot formats built on them.
//
// - OpenHRP / Choreonoid robot files (`Humanoid`/`Joint`/`Segment` PROTOs, .wrl): links are the
//   Joint nodes' DEF names, a link's frame is its Joint node's frame, Segments are summed into its
//   mass properties, an ExtraJoint is a loop closure, sensors are named frames (VTCPs), and the
//   link's geometry is the mesh reference `FILE.wrl#JOINT` (its shapes in its own frame).
// - OpenRAVE robot / kinbody XML and GraspIt robot XML: kinematics in XML over Inventor or VRML
//   geometry files.
// - `klimt import`: a plain CAD file's parts into a chain through a map (links = named nodes).
//
// Meshes from .wrl/.iv files (and FILE#NODE references to one node of them) are read wherever a
// mesh is allowed, by the one mesh loader that the renderer and simulator share.
// load_robot() reads all of these by extension. Target klimt::core.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "klimt/chain.hpp"
#include "klimt/io.hpp"

namespace klimt::cad {

/// True for the scene-graph formats: .wrl, .wrz, .vrml, .iv (also gzip-compressed, .gz).
bool is_scene_graph_file(const std::string& path);

/// Reads an OpenHRP/Choreonoid VRML97 robot file. A free root joint becomes a `floating` joint
/// (which klimt's dynamics and simulator do not support yet: `klimt simulate` refuses it).
/// Throws klimt::Error with FILE:LINE for syntax errors, a Joint under a Transform that is not the
/// identity, an unknown jointType or an ExtraJoint naming an unknown link.
Chain read_openhrp(const std::string& path, const LoadOptions& options = {});

/// Reads an OpenRAVE robot or kinbody XML file (hinge and slider joints; see README).
Chain read_openrave(const std::string& path, const LoadOptions& options = {});

/// Reads a GraspIt robot XML file (DH chains in mm and degrees).
Chain read_graspit(const std::string& path, const LoadOptions& options = {});

/// Which robot format an .xml file holds: "urdf", "openrave", "graspit" (by its elements).
std::string xml_robot_format(const std::string& text);

/// One named node of a CAD file, for writing a map.
struct Node {
  std::string name, type;
  int depth = 0;
  Eigen::Isometry3d X_file_node = Eigen::Isometry3d::Identity();  ///< its frame in the file's
  std::size_t triangles = 0;
  Eigen::AlignedBox3d bounds;  ///< in the file's frame
};
/// Every DEF'd node of a CAD file in traversal order.
std::vector<Node> list_nodes(const std::string& path);

/// `klimt import CAD --map MAP -o OUT.yaml`: builds the chain the map describes and writes it with
/// one mesh file per link next to OUT (OUT_LINK.stl, in the link frame). Returns the chain as
/// written. Throws klimt::Error naming the map's line for bad entries.
Chain import_cad(const std::string& cad_path, const std::string& map_path, const std::string& out_yaml);

}  // namespace klimt::cad
