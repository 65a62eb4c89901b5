// The frame description: from Model + Data to a plain list of items and overlays (no GL).
#include <algorithm>
#include <cmath>

#include "internal.hpp"
#include "klimt/error.hpp"

namespace klimt::render {

namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

Eigen::Matrix3d z_to(const Vector3d& axis) { return detail::rotation_z_to(axis); }

// Places an item of a body: its pose in the body, and in the world at the current pose.
Item& add_body_item(Frame& frame, Item item, int body, const Isometry3d& X_BG, const Data& data) {
  item.body = body;
  item.X_BG = X_BG;
  item.X_WG = body >= 0 ? data.X_WB[body] * X_BG : X_BG;
  frame.items.push_back(std::move(item));
  return frame.items.back();
}

std::vector<std::vector<int>> children_of(const Model& model) {
  std::vector<std::vector<int>> children(model.bodies.size());
  for (std::size_t b = 0; b < model.bodies.size(); ++b)
    if (model.bodies[b].parent >= 0) children[model.bodies[b].parent].push_back(static_cast<int>(b));
  return children;
}

// Path length from the base through the joint frames to each body's frame.
std::vector<double> path_lengths(const Model& model) {
  std::vector<double> s(model.bodies.size(), 0.0);
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    const Body& body = model.bodies[b];
    if (body.parent >= 0) s[b] = s[body.parent] + body.X_PJ.translation().norm();
  }
  return s;
}

bool behind_movable_joint(const Model& model, int body) {
  for (int b = body; b >= 0; b = model.bodies[b].parent)
    if (model.bodies[b].joint >= 0) return true;
  return false;
}

// Geometry from the kinematic parameters: joints as cylinders along their axes (prismatic joints
// as a rail over their travel), links as capsules between successive joint frames, sized from the
// chain's reach and tapering towards the tip.
class Generator {
 public:
  Generator(const Model& model, const Data& data, Frame& frame)
      : model_(model), data_(data), frame_(frame), children_(children_of(model)), s_(path_lengths(model)),
        reach_(chain_reach(model)) {}

  // Radius of a link at path length s from the base.
  double link_radius(double s) const { return 0.04 * reach_ * (1.0 - 0.45 * std::min(1.0, s / reach_)); }

  void body(int b) {
    const Body& body = model_.bodies[b];
    const std::string& name = body.name;
    const double r = link_radius(s_[b]);
    if (body.joint >= 0) joint(b, r);
    // Links: capsules to the children's joint frames and to the end effectors on this body.
    std::vector<Vector3d> ends;
    for (int c : children_[b]) ends.push_back(model_.bodies[c].X_PJ.translation());
    for (const FrameInfo& f : model_.frames)
      if (f.body == b) ends.push_back(f.X_BF.translation());
    for (const Vector3d& end : ends) {
      const double length = end.norm();
      if (length < 1e-6 * reach_) continue;
      Item item;
      item.shape = Shape::Capsule;
      item.size = Vector3d(r, r, length);
      item.rgba = detail::kGeneratedLink;
      item.source = Source::Generated;
      item.name = name;
      Isometry3d X_BG = Isometry3d::Identity();
      X_BG.linear() = z_to(end);
      X_BG.translation() = 0.5 * end;
      add_body_item(frame_, std::move(item), b, X_BG, data_);
    }
    if (body.parent < 0) pedestal(b, r);
  }

 private:
  void joint(int b, double r) {
    const Body& body = model_.bodies[b];
    const JointInfo& j = model_.joints[body.joint];
    if (j.type == JointType::Floating || j.type == JointType::Fixed) return;
    Item item;
    item.rgba = detail::kGeneratedJoint;
    item.source = Source::Generated;
    item.name = body.name;
    const double rj = 1.45 * r;
    if (j.type == JointType::Prismatic) {
      // A rail fixed to the parent, over the joint's travel where it is bounded.
      const bool bounded = std::isfinite(j.lower) && std::isfinite(j.upper);
      const double travel = bounded ? j.upper - j.lower : 0;
      const double length = std::max(2.5 * rj, travel + 1.5 * rj);
      const double mid = bounded ? 0.5 * (j.lower + j.upper) : 0;
      item.shape = Shape::Box;
      item.size = Vector3d(1.2 * rj, 1.2 * rj, length);
      Isometry3d X_JG = Isometry3d::Identity();
      X_JG.linear() = z_to(j.axis);
      X_JG.translation() = mid * j.axis.normalized();
      const Isometry3d X_PG = body.X_PJ * X_JG;
      if (body.parent >= 0) add_body_item(frame_, std::move(item), body.parent, X_PG, data_);
      else add_body_item(frame_, std::move(item), -1, X_PG, data_);
      return;
    }
    // Revolute: the rotation about the axis keeps the axis, so the cylinder sits in the body frame.
    item.shape = Shape::Cylinder;
    item.size = Vector3d(rj, rj, 2.4 * rj);
    Isometry3d X_BG = Isometry3d::Identity();
    X_BG.linear() = z_to(j.axis);
    add_body_item(frame_, std::move(item), b, X_BG, data_);
  }

  // A flat foot under a chain's first joint, fixed in the world.
  void pedestal(int b, double r) {
    const Body& body = model_.bodies[b];
    Item item;
    item.shape = Shape::Cylinder;
    item.size = Vector3d(2.2 * r, 2.2 * r, 0.8 * r);
    item.rgba = detail::kGeneratedJoint;
    item.source = Source::Generated;
    item.name = body.name;
    Isometry3d X_JG = Isometry3d::Identity();
    X_JG.translation() = Vector3d(0, 0, -0.4 * r);
    add_body_item(frame_, std::move(item), -1, body.X_PJ * X_JG, data_);
  }

  const Model& model_;
  const Data& data_;
  Frame& frame_;
  std::vector<std::vector<int>> children_;
  std::vector<double> s_;
  double reach_;
};

}  // namespace

// ---- Frame ---------------------------------------------------------------------------------

namespace {
Item& push_primitive(Frame& frame, Shape shape, const Vector3d& size, const Isometry3d& X_WG, const Vector4d& rgba) {
  Item item;
  item.shape = shape;
  item.size = size;
  item.X_WG = X_WG;
  item.X_BG = X_WG;
  item.rgba = rgba;
  frame.items.push_back(std::move(item));
  return frame.items.back();
}
}  // namespace

Item& Frame::add_box(const Vector3d& size, const Isometry3d& X_WG, const Vector4d& rgba) {
  return push_primitive(*this, Shape::Box, size, X_WG, rgba);
}
Item& Frame::add_cylinder(double radius, double length, const Isometry3d& X_WG, const Vector4d& rgba) {
  return push_primitive(*this, Shape::Cylinder, Vector3d(radius, radius, length), X_WG, rgba);
}
Item& Frame::add_sphere(double radius, const Vector3d& p_W, const Vector4d& rgba) {
  Isometry3d X = Isometry3d::Identity();
  X.translation() = p_W;
  return push_primitive(*this, Shape::Sphere, Vector3d::Constant(radius), X, rgba);
}
Item& Frame::add_capsule(double radius, double length, const Isometry3d& X_WG, const Vector4d& rgba) {
  return push_primitive(*this, Shape::Capsule, Vector3d(radius, radius, length), X_WG, rgba);
}
Item& Frame::add_cone(double radius, double height, const Isometry3d& X_WG, const Vector4d& rgba) {
  return push_primitive(*this, Shape::Cone, Vector3d(radius, radius, height), X_WG, rgba);
}
Item& Frame::add_mesh(MeshHandle mesh, const Isometry3d& X_WG, const Vector4d& rgba) {
  if (!mesh) throw Error("render::Frame::add_mesh: no mesh");
  Item& item = push_primitive(*this, Shape::Mesh, Vector3d::Ones(), X_WG, rgba);
  item.mesh = std::move(mesh);
  return item;
}

Item& Frame::add_geometry(const Geometry& g, const Isometry3d& X_WB, const Vector4d& rgba, MeshCache* cache) {
  const Isometry3d X_WG = X_WB * g.origin.transform();
  Item* item = nullptr;
  switch (g.kind) {
    case Geometry::Kind::Box:
      item = &add_box(g.size, X_WG, rgba);
      break;
    case Geometry::Kind::Cylinder:
      item = &add_cylinder(g.radius, g.length, X_WG, rgba);
      break;
    case Geometry::Kind::Sphere:
      item = &add_sphere(g.radius, X_WG.translation(), rgba);
      item->X_WG = X_WG;
      break;
    case Geometry::Kind::Capsule:
      item = &add_capsule(g.radius, g.length, X_WG, rgba);
      break;
    case Geometry::Kind::Mesh: {
      const std::string& path = g.mesh_path.empty() ? g.mesh_uri : g.mesh_path;
      item = &add_mesh((cache ? *cache : MeshCache::shared()).get(path, g.scale), X_WG, rgba);
      break;
    }
  }
  if (g.color) item->rgba = *g.color;
  item->name = g.name;
  return *item;
}

Axes& Frame::add_axes(const Isometry3d& X_WF, double length, const std::string& name) {
  Axes a;
  a.X_WF = X_WF;
  a.length = length;
  a.name = name;
  axes.push_back(std::move(a));
  return axes.back();
}

Trail& Frame::add_trail(std::vector<Vector3d> points, const Vector4d& rgba) {
  Trail t;
  t.points = std::move(points);
  t.rgba = rgba;
  trails.push_back(std::move(t));
  return trails.back();
}

Contact& Frame::add_contact(const Vector3d& p_W, const Vector3d& f_W) {
  contacts.push_back({p_W, f_W});
  return contacts.back();
}

Label& Frame::add_label(const Vector3d& p_W, const std::string& text) {
  Label l;
  l.p_W = p_W;
  l.p_B = p_W;
  l.text = text;
  labels.push_back(std::move(l));
  return labels.back();
}

Eigen::AlignedBox3d Frame::bounds() const {
  Eigen::AlignedBox3d box;
  for (const Item& item : items) box.extend(detail::world_bounds(item));
  for (const Trail& t : trails)
    for (const Vector3d& p : t.points) box.extend(p);
  return box;
}

// ---- From the model ----------------------------------------------------------------------

double chain_reach(const Model& model) {
  const std::vector<double> s = path_lengths(model);
  double reach = 0;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) reach = std::max(reach, s[b]);
  for (const FrameInfo& f : model.frames)
    reach = std::max(reach, (f.body >= 0 ? s[f.body] : 0.0) + f.X_BF.translation().norm());
  return reach > 1e-9 ? reach : 0.1;
}

std::vector<FrameId> tcp_frames(const Model& model) {
  std::vector<FrameId> out;
  for (std::size_t f = 0; f < model.frames.size(); ++f) out.push_back({-1, static_cast<int>(f)});
  if (!out.empty()) return out;
  const auto children = children_of(model);
  std::vector<int> leaves, moving_leaves;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    if (!children[b].empty()) continue;
    const int body = static_cast<int>(b);
    leaves.push_back(body);
    if (!behind_movable_joint(model, body)) continue;
    moving_leaves.push_back(body);
    if (model.visual[b].empty() && model.collision[b].empty()) out.push_back({body, -1});
  }
  if (out.empty())
    for (int b : moving_leaves.empty() ? leaves : moving_leaves) out.push_back({b, -1});
  return out;
}

Frame build_frame(const Model& model, const Data& data, const FrameOptions& options) {
  Frame frame;
  MeshCache& cache = options.cache ? *options.cache : MeshCache::shared();
  bool model_has_geometry = false;
  for (std::size_t b = 0; b < model.bodies.size(); ++b)
    model_has_geometry = model_has_geometry || !model.visual[b].empty() || !model.collision[b].empty();

  Generator generator(model, data, frame);
  for (std::size_t bi = 0; bi < model.bodies.size(); ++bi) {
    const int b = static_cast<int>(bi);
    const std::vector<Geometry>* list = nullptr;
    Source source = Source::Visual;
    switch (options.geometry) {
      case GeometrySource::Auto:
        if (!model.visual[b].empty()) {
          list = &model.visual[b];
        } else if (!model.collision[b].empty()) {
          list = &model.collision[b];
          source = Source::Collision;
        } else if (!model_has_geometry || model.bodies[b].mass > 0) {
          generator.body(b);
        }
        break;
      case GeometrySource::Visual:
        list = &model.visual[b];
        break;
      case GeometrySource::Collision:
        list = &model.collision[b];
        source = Source::Collision;
        break;
      case GeometrySource::Generated:
        generator.body(b);
        break;
    }
    if (!list) continue;
    for (const Geometry& g : *list) {
      Item* added = nullptr;
      try {
        added = &frame.add_geometry(g, data.X_WB[b], detail::kDefaultLink, &cache);
      } catch (const Error& e) {
        throw Error("link '" + model.bodies[b].name + "': " + e.what());
      }
      Item& item = *added;
      item.source = source;
      item.body = b;
      item.X_BG = g.origin.transform();
      if (item.name.empty()) item.name = model.bodies[b].name;
    }
  }

  const double reach = chain_reach(model);
  const double axes_length = options.axes_length > 0 ? options.axes_length : 0.12 * reach;
  std::vector<FrameId> axes;
  if (options.tcp_axes) axes = tcp_frames(model);
  for (const std::string& name : options.axes_frames) axes.push_back(require_frame(model, name, "axes"));
  for (const FrameId& id : axes) {
    const std::string& name = id.frame >= 0 ? model.frames[id.frame].name : model.bodies[id.body].name;
    Axes& a = frame.add_axes(frame_pose(data, id), axes_length, name);
    a.body = id.frame >= 0 ? -1 : id.body;
    a.frame = id.frame;
  }
  if (options.joint_labels)
    for (const JointInfo& j : model.joints) {
      if (j.iq < 0) continue;  // dependent joints follow others; their names would crowd the picture
      Label& l = frame.add_label(data.X_WB[j.body].translation(), j.name);
      l.body = j.body;
      l.p_B = Vector3d::Zero();
    }

  // The ground under the lowest point of the robot (0 unless the robot reaches below it), made
  // for the robot as it stands now.
  const Eigen::AlignedBox3d box = frame.bounds();
  frame.ground.z = box.isEmpty() ? 0.0 : std::min(0.0, box.min().z());
  if (!box.isEmpty()) {
    frame.ground.center = box.center();
    frame.ground.radius = 0.5 * box.diagonal().norm();
  }
  return frame;
}

void update_poses(Frame& frame, const Model& model, const Data& data) {
  const int nb = static_cast<int>(model.bodies.size()), nf = static_cast<int>(model.frames.size());
  for (Item& item : frame.items)
    if (item.body >= 0 && item.body < nb) item.X_WG = data.X_WB[item.body] * item.X_BG;
  for (Axes& a : frame.axes) {
    if (a.frame >= 0 && a.frame < nf) a.X_WF = data.X_WF[a.frame];
    else if (a.body >= 0 && a.body < nb) a.X_WF = data.X_WB[a.body];
  }
  for (Label& l : frame.labels)
    if (l.body >= 0 && l.body < nb) l.p_W = data.X_WB[l.body] * l.p_B;
}

}  // namespace klimt::render
