// Writing a Chain as URDF, by hand (the text is ours: stable order, exact numbers).
//
// URDF is a tree of links joined by joints, rooted in one link. So: one base carrying a link
// (its root); links in chain order; one joint per successor, named by the child's joint_name();
// end effectors become massless links on fixed joints; linear dependencies become <mimic>.
// What URDF cannot express is an error: several bases carrying links, closed chains, expression
// dependencies, capsules. A root link that moves, or sits away from the global frame, gets a
// massless "world" link above it.
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "io/mesh_paths.hpp"
#include "model/coupling.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"

namespace klimt {
namespace {

std::string quoted(const std::string& s) {
  return "'" + s + "'";
}

std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

/// Text of an XML comment (no "--" inside).
std::string comment_text(std::string s) {
  for (std::string::size_type p = s.find("--"); p != std::string::npos; p = s.find("--", p)) {
    s.replace(p, 2, "- -");
  }
  return s;
}

class Writer {
 public:
  Writer(const Chain& chain, const std::string& out_dir) : chain_(chain), out_dir_(out_dir) {
    label_ = (chain.source.empty() ? std::string() : chain.source + ": ") + "chain " +
             quoted(chain.name) + ": URDF export";
  }

  std::string run() {
    plan();
    write();
    return out_.str();
  }

 private:
  // ---- Errors and numbers -----------------------------------------------------------------

  [[noreturn]] void fail(const std::string& what) const { throw Error(label_ + ": " + what); }

  std::string num(double v, const std::string& what) const {
    if (!std::isfinite(v)) fail(what + ": value " + format_number(v) + " is not finite");
    return format_number(v);
  }
  template <class Vector>
  std::string nums(const Vector& v, const std::string& what) const {
    std::string s;
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      if (i > 0) s += ' ';
      s += num(v[i], what);
    }
    return s;
  }

  // ---- The tree -----------------------------------------------------------------------------

  struct EndEffectorLink {
    std::string name;    ///< the end effector's name
    std::string parent;  ///< link it hangs on
    Attribute attribute;
    EndEffectorKind kind = EndEffectorKind::VTCP;
    std::string joint;  ///< name of its fixed joint
  };

  /// Checks that the chain is a tree URDF can hold and works out the names.
  void plan() {
    for (std::size_t i = 0; i < chain_.links.size(); ++i) {
      if (!link_index_.emplace(chain_.links[i].name, i).second) {
        fail("link name " + quoted(chain_.links[i].name) + " is used twice");
      }
    }
    std::map<std::string, EndEffectorKind> ee_kind;
    for (const EndEffector& ee : chain_.end_effectors) ee_kind[ee.name] = ee.kind;

    // The root: exactly one base that carries a link.
    std::vector<const Base*> link_bases;
    std::vector<const Base*> ee_bases;
    for (const Base& b : chain_.bases) {
      if (link_index_.count(b.name)) {
        link_bases.push_back(&b);
      } else if (ee_kind.count(b.name)) {
        ee_bases.push_back(&b);
      } else {
        fail("base " + quoted(b.name) + " carries neither a link nor an end effector");
      }
    }
    if (link_bases.size() != 1) {
      std::string names;
      for (const Base* b : link_bases) names += (names.empty() ? "" : ", ") + quoted(b->name);
      fail("URDF needs one root: " + std::to_string(link_bases.size()) + " bases carry links" +
           (names.empty() ? std::string() : " (" + names + ")"));
    }
    root_base_ = link_bases.front();
    const Link& root = chain_.links[link_index_.at(root_base_->name)];

    const Eigen::Matrix4d X = root_base_->attribute.transform().matrix();
    const bool base_at_origin = (X - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff() <= 1e-12;
    world_ = root.joint.type != JointType::Fixed || !base_at_origin;

    // Parents: each link attached exactly once (closures are not URDF).
    parent_.assign(chain_.links.size(), -1);
    std::vector<bool> attached(chain_.links.size(), false);
    attached[link_index_.at(root.name)] = true;
    std::set<std::string> ee_attached;
    for (std::size_t i = 0; i < chain_.links.size(); ++i) {
      const Link& link = chain_.links[i];
      for (const Successor& s : link.successors) {
        auto it = link_index_.find(s.name);
        if (it != link_index_.end()) {
          if (attached[it->second]) {
            fail("link " + quoted(s.name) +
                 " is attached twice (a closed chain); URDF cannot express closures");
          }
          attached[it->second] = true;
          parent_[it->second] = static_cast<int>(i);
        } else if (ee_kind.count(s.name)) {
          if (!ee_attached.insert(s.name).second) {
            fail("end effector " + quoted(s.name) + " is attached twice");
          }
          end_effectors_.push_back(
              EndEffectorLink{s.name, link.name, s.attribute, ee_kind.at(s.name), ""});
        } else {
          fail("link " + quoted(link.name) + ": successor " + quoted(s.name) +
               " is neither a link nor an end effector");
        }
      }
    }
    for (std::size_t i = 0; i < chain_.links.size(); ++i) {
      if (!attached[i]) fail("link " + quoted(chain_.links[i].name) + " is attached to nothing");
    }
    // Every link must reach the root (a ring of links attached to each other would not).
    for (std::size_t i = 0; i < chain_.links.size(); ++i) {
      std::size_t steps = 0;
      for (int j = static_cast<int>(i); parent_[j] != -1; j = parent_[j]) {
        if (++steps > chain_.links.size()) {
          fail("link " + quoted(chain_.links[i].name) + " is not connected to the root " +
               quoted(root.name));
        }
      }
    }

    // Names: links, end effectors and the world link share one namespace; joints another.
    std::set<std::string> link_names;
    for (const Link& l : chain_.links) link_names.insert(l.name);
    for (const EndEffectorLink& ee : end_effectors_) {
      if (!link_names.insert(ee.name).second) {
        fail("end effector " + quoted(ee.name) + " has the name of a link");
      }
    }
    for (const Base* b : ee_bases) {
      if (ee_attached.count(b->name) || !link_names.insert(b->name).second) {
        fail("end effector " + quoted(b->name) + " is attached twice");
      }
      ee_attached.insert(b->name);
    }
    if (world_) {
      world_name_ = "world";
      for (int k = 1; link_names.count(world_name_); ++k)
        world_name_ = "world_" + std::to_string(k);
      link_names.insert(world_name_);
    }
    for (std::size_t i = 0; i < chain_.links.size(); ++i) {
      if (!has_joint(i)) continue;
      const std::string& j = chain_.links[i].joint_name();
      if (!joint_names_.insert(j).second) fail("joint name " + quoted(j) + " is used twice");
    }
    // End effectors carried by bases hang on the world frame: the root link when it sits there.
    const std::string ee_base_parent = world_ ? world_name_ : root.name;
    for (const Base* b : ee_bases) {
      end_effectors_.push_back(
          EndEffectorLink{b->name, ee_base_parent, b->attribute, ee_kind.at(b->name), ""});
    }
    for (EndEffectorLink& ee : end_effectors_) {
      std::string j = ee.name + "_joint";
      for (int k = 1; joint_names_.count(j); ++k) j = ee.name + "_joint_" + std::to_string(k);
      joint_names_.insert(j);
      ee.joint = j;
    }
  }

  /// True when link i gets a <joint> (every link but a root that sits on the world frame).
  bool has_joint(std::size_t i) const { return parent_[i] != -1 || world_; }

  // ---- Text ---------------------------------------------------------------------------------

  void write() {
    out_ << "<?xml version=\"1.0\"?>\n";
    out_ << "<!-- Written by klimt";
    if (!chain_.source.empty()) out_ << " from " << comment_text(chain_.source);
    out_ << " -->\n";
    out_ << "<robot name=\"" << xml_escape(chain_.name.empty() ? "robot" : chain_.name) << "\">\n";
    if (world_) {
      out_ << "  <!-- "
           << comment_text("base " + quoted(root_base_->name) +
                           ": the global frame, as a massless link")
           << " -->\n";
      out_ << "  <link name=\"" << xml_escape(world_name_) << "\"/>\n";
    }
    for (const Link& link : chain_.links) write_link(link);
    for (const EndEffectorLink& ee : end_effectors_) {
      out_ << "  <!-- "
           << comment_text("end effector " + quoted(ee.name) + " (" + to_string(ee.kind) +
                           "): URDF has no end effectors; a massless link")
           << " -->\n";
      out_ << "  <link name=\"" << xml_escape(ee.name) << "\"/>\n";
    }
    for (std::size_t i = 0; i < chain_.links.size(); ++i) {
      if (!has_joint(i)) continue;
      const Link& link = chain_.links[i];
      if (parent_[i] == -1) {
        write_joint(link, world_name_, root_base_->attribute);
      } else {
        const Link& parent = chain_.links[parent_[i]];
        for (const Successor& s : parent.successors) {
          if (s.name == link.name) {
            write_joint(link, parent.name, s.attribute);
            break;
          }
        }
      }
    }
    for (const EndEffectorLink& ee : end_effectors_) {
      out_ << "  <joint name=\"" << xml_escape(ee.joint) << "\" type=\"fixed\">\n";
      write_origin(origin_of(ee.attribute), "end effector " + quoted(ee.name), "    ", true);
      out_ << "    <parent link=\"" << xml_escape(ee.parent) << "\"/>\n";
      out_ << "    <child link=\"" << xml_escape(ee.name) << "\"/>\n";
      out_ << "  </joint>\n";
    }
    out_ << "</robot>\n";
  }

  static Origin origin_of(const Attribute& a) {
    if (a.steps.empty()) return Origin{};
    if (a.steps.size() == 1 && !a.steps.front().is_dh) return a.steps.front().origin;
    return Origin::from_transform(a.transform());  // DH rows and compositions
  }

  void write_origin(const Origin& o, const std::string& what, const std::string& indent,
                    bool always) {
    if (!always && o.xyz.isZero(0) && o.rpy.isZero(0)) return;
    out_ << indent << "<origin xyz=\"" << nums(o.xyz, what) << "\" rpy=\"" << nums(o.rpy, what)
         << "\"/>\n";
  }

  void write_link(const Link& link) {
    const std::string what = "link " + quoted(link.name);
    if (link.value != 0) {
      warn(label_ + ": " + what + ": the joint value " + format_number(link.value) +
           " cannot be written to URDF; dropped");
    }
    if (link.joint.elastic)
      warn(label_ + ": joint " + quoted(link.joint_name()) + ": its elasticity (stiffness, damping, motor inertia) "
           "cannot be written to URDF; dropped");
    if (link.joint.dynamics.armature != 0)
      warn(label_ + ": joint " + quoted(link.joint_name()) + ": its armature " + format_number(link.joint.dynamics.armature) +
           " cannot be written to URDF; dropped");
    const bool empty = !link.ext.inertial && link.ext.visual.empty() && link.ext.collision.empty();
    out_ << "  <link name=\"" << xml_escape(link.name) << "\"" << (empty ? "/>\n" : ">\n");
    if (empty) return;
    if (link.ext.inertial) {
      const Inertial& in = *link.ext.inertial;
      const std::string w = what + ": inertial";
      const auto& I = in.inertia;  // ixx iyy izz ixy ixz iyz
      out_ << "    <inertial>\n";
      write_origin(in.origin, w, "      ", false);
      out_ << "      <mass value=\"" << num(in.mass, w) << "\"/>\n";
      out_ << "      <inertia ixx=\"" << num(I[0], w) << "\" ixy=\"" << num(I[3], w) << "\" ixz=\""
           << num(I[4], w) << "\" iyy=\"" << num(I[1], w) << "\" iyz=\"" << num(I[5], w)
           << "\" izz=\"" << num(I[2], w) << "\"/>\n";
      out_ << "    </inertial>\n";
    }
    for (const Geometry& g : link.ext.visual) write_geometry(link, g, "visual");
    for (const Geometry& g : link.ext.collision) write_geometry(link, g, "collision");
    out_ << "  </link>\n";
  }

  void write_geometry(const Link& link, const Geometry& g, const char* element) {
    const std::string what = "link " + quoted(link.name) + ": " + element +
                             (g.name.empty() ? std::string() : " " + quoted(g.name));
    out_ << "    <" << element;
    if (!g.name.empty()) out_ << " name=\"" << xml_escape(g.name) << "\"";
    out_ << ">\n";
    write_origin(g.origin, what, "      ", false);
    out_ << "      <geometry>\n        ";
    switch (g.kind) {
      case Geometry::Kind::Box: out_ << "<box size=\"" << nums(g.size, what) << "\"/>"; break;
      case Geometry::Kind::Cylinder:
        out_ << "<cylinder radius=\"" << num(g.radius, what) << "\" length=\""
             << num(g.length, what) << "\"/>";
        break;
      case Geometry::Kind::Sphere:
        out_ << "<sphere radius=\"" << num(g.radius, what) << "\"/>";
        break;
      case Geometry::Kind::Capsule: fail(what + ": URDF has no capsule");
      case Geometry::Kind::Mesh: {
        const std::string filename = detail::mesh_reference(g, out_dir_);
        if (filename.empty()) fail(what + ": mesh without a file name");
        out_ << "<mesh filename=\"" << xml_escape(filename) << "\"";
        if (g.scale != Eigen::Vector3d::Ones()) out_ << " scale=\"" << nums(g.scale, what) << "\"";
        out_ << "/>";
        break;
      }
    }
    out_ << "\n      </geometry>\n";
    if (std::string(element) == "visual" && (g.color || !g.material.empty())) {
      out_ << "      <material name=\"" << xml_escape(g.material) << "\"";
      if (g.color) {
        out_ << ">\n        <color rgba=\"" << nums(*g.color, what + ": color") << "\"/>\n"
             << "      </material>\n";
      } else {
        out_ << "/>\n";
      }
    }
    out_ << "    </" << element << ">\n";
  }

  void write_limits(const Link& link) {
    const Limits& l = link.ext.limits;
    const std::string what = "joint " + quoted(link.joint_name()) + ": limit";
    if (l.acceleration || l.jerk) {
      warn(label_ + ": " + what + "s on acceleration and jerk cannot be written to URDF; dropped");
    }
    out_ << "    <limit";
    if (link.joint.type != JointType::Continuous) {
      double lower = 0, upper = 0;  // 0 0: read back as "not given"
      if (l.lower && l.upper) {
        lower = *l.lower;
        upper = *l.upper;
      } else if (l.lower || l.upper) {
        warn(label_ + ": " + what +
             ": URDF cannot express a one-sided position limit; "
             "written without position limits");
      }
      out_ << " lower=\"" << num(lower, what) << "\" upper=\"" << num(upper, what) << "\"";
    }
    out_ << " effort=\"" << num(l.effort.value_or(0), what) << "\" velocity=\""
         << num(l.velocity.value_or(0), what) << "\"/>\n";
  }

  void write_mimic(const Link& link) {
    const Dependency& d = link.depends;
    const std::string what = "link " + quoted(link.name) + ": dependency";
    if (d.on.size() != 1) {
      fail(what + " has " + std::to_string(d.on.size()) +
           " inputs; URDF's <mimic> takes exactly one joint");
    }
    // An affine expression ("0.8*x", "-x") is written as the mimic it is.
    const auto linear = detail::linear_dependency(d, label_ + ": " + what);
    if (!linear) {
      fail(what + " '" + d.fn +
           "' is an expression; URDF's <mimic> only expresses "
           "multiplier * x + offset of one joint");
    }
    auto it = link_index_.find(d.on.front());
    if (it == link_index_.end()) fail(what + " on unknown link " + quoted(d.on.front()));
    if (!has_joint(it->second)) {
      fail(what + " on the root link " + quoted(d.on.front()) + ", which has no URDF joint");
    }
    out_ << "    <mimic joint=\"" << xml_escape(chain_.links[it->second].joint_name())
         << "\" multiplier=\"" << num(linear->first, what) << "\" offset=\"" << num(linear->second, what)
         << "\"/>\n";
  }

  void write_joint(const Link& link, const std::string& parent, const Attribute& attribute) {
    const std::string what = "joint " + quoted(link.joint_name());
    out_ << "  <joint name=\"" << xml_escape(link.joint_name()) << "\" type=\""
         << to_string(link.joint.type) << "\">\n";
    write_origin(origin_of(attribute), what, "    ", true);
    out_ << "    <parent link=\"" << xml_escape(parent) << "\"/>\n";
    out_ << "    <child link=\"" << xml_escape(link.name) << "\"/>\n";
    out_ << "    <axis xyz=\"" << nums(link.joint.axis, what + ": axis") << "\"/>\n";
    if (is_scalar(link.joint.type)) write_limits(link);
    if (const JointDynamics& d = link.joint.dynamics; d.damping != 0 || d.friction != 0)
      out_ << "    <dynamics damping=\"" << num(d.damping, "joint dynamics") << "\" friction=\""
           << num(d.friction, "joint dynamics") << "\"/>\n";
    if (!link.depends.empty()) write_mimic(link);
    out_ << "  </joint>\n";
  }

  const Chain& chain_;
  const std::string out_dir_;
  std::string label_;
  std::ostringstream out_;
  std::map<std::string, std::size_t> link_index_;
  const Base* root_base_ = nullptr;
  bool world_ = false;
  std::string world_name_;
  std::vector<int> parent_;  ///< parent link index; -1 for the root
  std::vector<EndEffectorLink> end_effectors_;
  std::set<std::string> joint_names_;
};

}  // namespace

std::string write_urdf(const Chain& chain, const std::string& out_dir) {
  return Writer(chain, out_dir).run();
}

}  // namespace klimt
