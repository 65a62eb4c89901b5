// `klimt import CAD --map MAP.yaml -o robot.yaml` (cad.hpp): the paper's first way of modelling, a
// CAD file's parts into a chain. The map names the nodes of each link and the joint between
// consecutive links; every link's parts are written as one binary STL file in the link's frame,
// and the mass properties not given come from the closed meshes and a density.
#include <fnmatch.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "cad/scene.hpp"
#include "io/mesh_file.hpp"
#include "klimt/cad.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"

namespace klimt::cad {
namespace {

namespace fs = std::filesystem;

class MapReader {
 public:
  explicit MapReader(std::string map_path) : path_(std::move(map_path)) {}

  [[noreturn]] void fail(const YAML::Node& n, const std::string& what) const {
    const int line = n.IsDefined() && n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
    throw Error(path_ + (line > 0 ? ":" + std::to_string(line) : "") + ": " + what);
  }
  void keys(const YAML::Node& n, const std::string& ctx, std::set<std::string> allowed) const {
    if (!n.IsMap()) fail(n, ctx + ": expected a map");
    for (const auto& kv : n)
      if (!allowed.count(kv.first.Scalar())) fail(kv.first, ctx + ": unknown key '" + kv.first.Scalar() + "'");
  }
  double num(const YAML::Node& n, const std::string& ctx) const {
    try {
      const double v = n.as<double>();
      if (!std::isfinite(v)) fail(n, ctx + ": not a finite number");
      return v;
    } catch (const YAML::Exception&) {
      fail(n, ctx + ": '" + (n.IsScalar() ? n.Scalar() : std::string("?")) + "' is not a number");
    }
  }
  Eigen::Vector3d vec3(const YAML::Node& n, const std::string& ctx) const {
    if (!n.IsSequence() || n.size() != 3) fail(n, ctx + ": expected [x, y, z]");
    return {num(n[0], ctx), num(n[1], ctx), num(n[2], ctx)};
  }
  std::string str(const YAML::Node& n, const std::string& ctx) const {
    if (!n.IsScalar()) fail(n, ctx + ": expected text");
    return n.Scalar();
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

void write_stl(const std::string& path, const io::MeshData& m) {
  std::string out(80, '\0');
  std::memcpy(out.data(), "klimt import", 12);
  const auto count = static_cast<std::uint32_t>(m.triangles());
  out.append(reinterpret_cast<const char*>(&count), 4);
  for (std::size_t t = 0; t < m.triangles(); ++t) {
    const Eigen::Vector3f a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
                          c = m.positions[m.indices[3 * t + 2]];
    Eigen::Vector3f n = (b - a).cross(c - a);
    if (n.norm() > 0) n.normalize();
    for (const Eigen::Vector3f& v : {n, a, b, c}) out.append(reinterpret_cast<const char*>(v.data()), 12);
    out.append(2, '\0');
  }
  write_file_atomically(path, out);
}

void append(io::MeshData& into, const io::MeshData& part, const Eigen::Isometry3f& X) {
  const auto base = static_cast<std::uint32_t>(into.positions.size());
  const Eigen::Matrix3f N = X.linear().inverse().transpose();
  for (std::size_t i = 0; i < part.positions.size(); ++i) {
    into.positions.push_back(X * part.positions[i]);
    into.normals.push_back((N * part.normals[i]).normalized());
    into.colors.push_back(part.colors[i]);
  }
  for (std::uint32_t i : part.indices) into.indices.push_back(base + i);
}

}  // namespace

Chain import_cad(const std::string& cad_path, const std::string& map_path, const std::string& out_yaml) {
  const MapReader r(map_path);
  YAML::Node map;
  try {
    map = YAML::LoadFile(map_path);
  } catch (const YAML::BadFile&) {
    throw Error(map_path + ": cannot be read");
  } catch (const YAML::Exception& e) {
    throw Error(map_path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  r.keys(map, "map", {"name", "density", "links"});
  const std::vector<NodeInfo> nodes = node_tree(cad_path);
  auto find_nodes = [&](const YAML::Node& patterns, const std::string& ctx) {
    std::vector<const NodeInfo*> found;
    std::set<std::string> seen;
    const YAML::Node list = patterns.IsSequence() ? patterns : YAML::Node(YAML::NodeType::Sequence);
    if (!patterns.IsSequence()) const_cast<YAML::Node&>(list).push_back(patterns);
    for (const YAML::Node& p : list) {
      const std::string pattern = r.str(p, ctx);
      bool any = false;
      for (const NodeInfo& n : nodes)
        if (fnmatch(pattern.c_str(), n.name.c_str(), 0) == 0) {
          any = true;
          if (seen.insert(n.name).second) found.push_back(&n);
        }
      if (!any) {
        std::vector<std::string> names;
        for (const NodeInfo& n : nodes) names.push_back(n.name);
        r.fail(p, ctx + ": " + unknown_name("node", pattern, names) + " in " + cad_path);
      }
    }
    return found;
  };
  const double density = map["density"] ? r.num(map["density"], "density") : 1000.0;
  if (!(density > 0)) r.fail(map["density"], "density must be positive");
  if (!map["links"] || !map["links"].IsSequence() || map["links"].size() == 0) r.fail(map, "map: needs 'links', a list");

  Chain chain;
  chain.name = map["name"] ? r.str(map["name"], "name") : fs::path(cad_path).stem().string();
  const fs::path out_dir = fs::absolute(out_yaml).parent_path();
  const std::string stem = fs::path(out_yaml).stem().string();
  std::map<std::string, Eigen::Isometry3d> X_FL;  // link frames in the CAD file's frame
  std::string previous;
  for (const YAML::Node& e : map["links"]) {
    r.keys(e, "link", {"name", "nodes", "parent", "joint", "limits", "inertial", "value"});
    if (!e["name"]) r.fail(e, "link: needs a 'name'");
    Link l;
    l.name = r.str(e["name"], "link");
    l.line = e.Mark().line + 1;
    const std::string ctx = "link '" + l.name + "'";
    if (chain.find_link(l.name)) r.fail(e["name"], ctx + ": a second link of that name");
    const std::string parent = e["parent"] ? r.str(e["parent"], ctx) : previous;
    if (!parent.empty() && !chain.find_link(parent)) r.fail(e["parent"], ctx + ": parent: no link named '" + parent + "' above it");
    // The link frame: the file's frame for the first link; for the others the joint's point (with
    // the file's axes) or the marker node's frame.
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    if (e["joint"]) {
      const YAML::Node& j = e["joint"];
      r.keys(j, ctx + " joint", {"type", "axis", "point", "marker"});
      l.joint.type = joint_type_from_string(j["type"] ? r.str(j["type"], ctx) : "revolute", map_path + ": " + ctx);
      if (l.joint.type == JointType::Floating) r.fail(j, ctx + ": a floating joint cannot be imported");
      Eigen::Vector3d axis = j["axis"] ? r.vec3(j["axis"], ctx + " axis") : Eigen::Vector3d::UnitZ();
      if (j["marker"]) {
        const std::string m = r.str(j["marker"], ctx);
        const auto it = std::find_if(nodes.begin(), nodes.end(), [&](const NodeInfo& n) { return n.name == m; });
        if (it == nodes.end()) r.fail(j["marker"], ctx + ": marker: no node named '" + m + "' in " + cad_path);
        X = it->X_file_node;
        X.linear() = Eigen::Quaterniond(X.linear()).normalized().toRotationMatrix();  // a scaled marker: its axes
        if (j["point"]) r.fail(j["point"], ctx + ": give the joint's point or a marker, not both");
        // The axis of a marker joint is in the marker's frame (its z by default).
      } else {
        if (j["point"]) X.translation() = r.vec3(j["point"], ctx + " point");
      }
      if (!(axis.norm() > 0)) r.fail(j, ctx + ": the joint axis is the zero vector");
      l.joint.axis = axis.normalized();
    } else if (!parent.empty()) {
      l.joint.type = JointType::Fixed;
    }
    if (!parent.empty() && !is_scalar(l.joint.type) && l.joint.type != JointType::Fixed)
      r.fail(e, ctx + ": joint type must be revolute, continuous, prismatic or fixed");
    if (e["limits"]) {
      const YAML::Node& lim = e["limits"];
      r.keys(lim, ctx + " limits", {"lower", "upper", "velocity", "acceleration", "jerk", "effort"});
      if (lim["lower"]) l.ext.limits.lower = r.num(lim["lower"], ctx);
      if (lim["upper"]) l.ext.limits.upper = r.num(lim["upper"], ctx);
      if (lim["velocity"]) l.ext.limits.velocity = r.num(lim["velocity"], ctx);
      if (lim["acceleration"]) l.ext.limits.acceleration = r.num(lim["acceleration"], ctx);
      if (lim["jerk"]) l.ext.limits.jerk = r.num(lim["jerk"], ctx);
      if (lim["effort"]) l.ext.limits.effort = r.num(lim["effort"], ctx);
    }
    if (e["value"]) l.value = r.num(e["value"], ctx);
    X_FL[l.name] = X;
    // The parts: every named node matched, in the link's frame, one STL file.
    io::MeshData mesh;
    if (e["nodes"]) {
      for (const NodeInfo* n : find_nodes(e["nodes"], ctx + " nodes")) {
        const io::MeshData part = read_triangles(cad_path, n->name);
        append(mesh, part, (X.inverse() * n->X_file_node).cast<float>());
      }
    }
    if (mesh.triangles() > 0) {
      const fs::path file = out_dir / (stem + "_" + l.name + ".stl");
      write_stl(file.string(), mesh);
      Geometry g;
      g.kind = Geometry::Kind::Mesh;
      g.mesh_uri = file.filename().string();
      g.mesh_path = file.string();
      l.ext.visual.push_back(g);
      l.ext.collision.push_back(g);
    }
    if (e["inertial"]) {
      const YAML::Node& in = e["inertial"];
      r.keys(in, ctx + " inertial", {"mass", "com", "inertia"});
      Inertial inertial;
      if (!in["mass"]) r.fail(in, ctx + ": inertial needs 'mass'");
      inertial.mass = r.num(in["mass"], ctx);
      if (in["com"]) inertial.origin.xyz = r.vec3(in["com"], ctx);
      if (in["inertia"]) {
        if (!in["inertia"].IsSequence() || in["inertia"].size() != 6) r.fail(in["inertia"], ctx + ": inertia: 6 numbers");
        for (int i = 0; i < 6; ++i) inertial.inertia[static_cast<std::size_t>(i)] = r.num(in["inertia"][i], ctx);
      }
      l.ext.inertial = inertial;
    } else if (mesh.triangles() > 0 && io::is_closed(mesh)) {
      const io::SolidProperties p = io::solid_properties(mesh, density);
      if (p.volume > 0) {
        Inertial inertial;
        inertial.mass = p.mass;
        inertial.origin.xyz = p.com;
        const Eigen::Matrix3d& I = p.inertia;
        inertial.inertia = {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)};
        l.ext.inertial = inertial;
      }
    } else if (mesh.triangles() > 0) {
      warn(map_path + ": " + ctx + ": its parts' meshes are not closed: no mass properties from them (give 'inertial')");
    }
    if (parent.empty()) {
      Base b;
      b.name = l.name;
      chain.bases.push_back(b);
    } else {
      Successor s;
      s.name = l.name;
      s.attribute = Attribute::from_origin(Origin::from_transform(X_FL[parent].inverse() * X));
      s.line = l.line;
      chain.find_link(parent)->successors.push_back(s);
    }
    chain.links.push_back(l);
    previous = l.name;
  }
  chain.source = out_yaml;
  save_robot(chain, out_yaml);
  return chain;
}

}  // namespace klimt::cad
