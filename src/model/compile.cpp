// compile(Chain) -> Model. All validation of a chain happens here, once; the algorithms then
// trust the Model.
#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <unordered_map>

#include "chain/graph.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "model/coupling.hpp"

namespace klimt {
namespace {

// Builds "FILE:LINE: " prefixes for messages.
struct Context {
  const Chain& chain;
  std::string where(int line) const {
    std::string file = chain.source.empty() ? "chain '" + chain.name + "'" : chain.source;
    return line > 0 ? file + ":" + std::to_string(line) : file;
  }
  [[noreturn]] void fail(int line, const std::string& what) const { throw Error(where(line) + ": " + what); }
};

void check_finite(const Context& ctx, int line, const std::string& element, const std::string& field,
                  double v) {
  if (!std::isfinite(v))
    ctx.fail(line, element + ": " + field + " is " + format_number(v) + " (must be a finite number)");
}

void check_finite(const Context& ctx, int line, const std::string& element, const std::string& field,
                  const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) check_finite(ctx, line, element, field + "[" + std::to_string(i) + "]", v[i]);
}

void check_origin(const Context& ctx, int line, const std::string& element, const std::string& field,
                  const Origin& o) {
  check_finite(ctx, line, element, field + " xyz", o.xyz);
  check_finite(ctx, line, element, field + " rpy", o.rpy);
}

void check_attribute(const Context& ctx, int line, const std::string& element, const Attribute& a) {
  for (const Attribute::Step& s : a.steps) {
    if (s.is_dh) {
      check_finite(ctx, line, element, "dh a", s.dh.a);
      check_finite(ctx, line, element, "dh alpha", s.dh.alpha);
      check_finite(ctx, line, element, "dh d", s.dh.d);
      check_finite(ctx, line, element, "dh theta", s.dh.theta);
    } else {
      check_origin(ctx, line, element, "origin", s.origin);
    }
  }
}

void check_geometry(const Context& ctx, int line, const std::string& element, const Geometry& g) {
  check_origin(ctx, line, element, "geometry origin", g.origin);
  check_finite(ctx, line, element, "geometry size", g.size);
  check_finite(ctx, line, element, "geometry radius", g.radius);
  check_finite(ctx, line, element, "geometry length", g.length);
  check_finite(ctx, line, element, "mesh scale", g.scale);
  if ((g.size.array() < 0).any() || g.radius < 0 || g.length < 0)
    ctx.fail(line, element + ": geometry dimensions must not be negative");
  if (g.kind == Geometry::Kind::Mesh && g.mesh_uri.empty() && g.mesh_path.empty())
    ctx.fail(line, element + ": mesh without a file name");
}

void check_link(const Context& ctx, const Link& l) {
  const std::string el = "link '" + l.name + "'";
  if (l.name.empty()) ctx.fail(l.line, "a link without a name");
  check_finite(ctx, l.line, el, "value", l.value);
  check_finite(ctx, l.line, el, "joint axis", l.joint.axis);
  if (l.joint.type != JointType::Fixed && l.joint.type != JointType::Floating &&
      l.joint.axis.norm() < 1e-12)
    ctx.fail(l.line, el + ": joint axis is zero");
  if (l.joint.elastic) {
    // A spring needs a joint with one coordinate to act along, and a motor with inertia behind it.
    const Elastic& e = *l.joint.elastic;
    if (!is_scalar(l.joint.type))
      ctx.fail(l.line, el + ": elastic: a " + to_string(l.joint.type) + " joint cannot be elastic (only revolute, continuous or prismatic)");
    if (!l.depends.empty())
      ctx.fail(l.line, el + ": elastic: a dependent joint cannot be elastic (its motion comes from the joints it depends on)");
    check_finite(ctx, l.line, el, "elastic stiffness", e.stiffness);
    check_finite(ctx, l.line, el, "elastic damping", e.damping);
    check_finite(ctx, l.line, el, "elastic motor_inertia", e.motor_inertia);
    if (!(e.stiffness > 0))
      ctx.fail(l.line, el + ": elastic: stiffness is " + format_number(e.stiffness) + " (must be positive)");
    if (!(e.motor_inertia > 0))
      ctx.fail(l.line, el + ": elastic: motor_inertia is " + format_number(e.motor_inertia) + " (must be positive)");
    if (e.damping < 0) ctx.fail(l.line, el + ": elastic: damping is " + format_number(e.damping) + " (must not be negative)");
  }
  {
    const JointDynamics& jd = l.joint.dynamics;
    if (!jd.empty() && !is_scalar(l.joint.type))
      ctx.fail(l.line, el + ": dynamics: a " + to_string(l.joint.type) +
                           " joint has no damping, friction or armature (only revolute, continuous or prismatic)");
    const std::pair<const char*, double> values[] = {{"damping", jd.damping}, {"friction", jd.friction}, {"armature", jd.armature}};
    for (const auto& [name, value] : values) {
      check_finite(ctx, l.line, el, std::string("dynamics ") + name, value);
      if (value < 0) ctx.fail(l.line, el + ": dynamics: " + name + " is " + format_number(value) + " (must not be negative)");
    }
  }
  const Limits& lim = l.ext.limits;
  auto fin = [&](const std::optional<double>& v, const char* name, bool positive) {
    if (!v) return;
    check_finite(ctx, l.line, el, std::string("limit ") + name, *v);
    if (positive && *v <= 0)
      ctx.fail(l.line, el + ": limit " + name + " is " + format_number(*v) + " (must be positive)");
  };
  fin(lim.lower, "lower", false);
  fin(lim.upper, "upper", false);
  fin(lim.velocity, "velocity", true);
  fin(lim.acceleration, "acceleration", true);
  fin(lim.jerk, "jerk", true);
  fin(lim.effort, "effort", true);
  if (lim.lower && lim.upper && *lim.lower > *lim.upper)
    ctx.fail(l.line, el + ": lower limit " + format_number(*lim.lower) + " is above upper limit " +
                         format_number(*lim.upper));
  if (l.ext.inertial) {
    const Inertial& in = *l.ext.inertial;
    check_finite(ctx, l.line, el, "mass", in.mass);
    check_origin(ctx, l.line, el, "inertial origin", in.origin);
    for (int i = 0; i < 6; ++i) check_finite(ctx, l.line, el, "inertia", in.inertia[i]);
    if (in.mass < 0) ctx.fail(l.line, el + ": negative mass " + format_number(in.mass));
    for (int i = 0; i < 3; ++i)
      if (in.inertia[i] < 0)
        ctx.fail(l.line, el + ": negative principal inertia " + format_number(in.inertia[i]));
    const double a = in.inertia[0], b = in.inertia[1], c = in.inertia[2];
    const double slack = 1e-9 * (a + b + c);
    if (a + b < c - slack || b + c < a - slack || a + c < b - slack)
      warn(ctx.where(l.line) + ": " + el + ": inertia violates the triangle inequality (not physical)");
  }
  for (const Geometry& g : l.ext.visual) check_geometry(ctx, l.line, el, g);
  for (const Geometry& g : l.ext.collision) check_geometry(ctx, l.line, el, g);
  for (const Successor& s : l.successors) check_attribute(ctx, s.line ? s.line : l.line, el, s.attribute);
  if (!l.depends.empty()) {
    check_finite(ctx, l.line, el, "dependency multiplier", l.depends.multiplier);
    check_finite(ctx, l.line, el, "dependency offset", l.depends.offset);
  }
}

// Checks names: duplicates, unknown successors and bases, end effectors attached exactly once.
void check_names(const Context& ctx, const Chain& chain) {
  std::unordered_map<std::string, int> links, ees;
  for (const Link& l : chain.links)
    if (!links.emplace(l.name, l.line).second) ctx.fail(l.line, "duplicate link name '" + l.name + "'");
  for (const EndEffector& e : chain.end_effectors) {
    if (e.name.empty()) ctx.fail(e.line, "an end effector without a name");
    if (!ees.emplace(e.name, e.line).second) ctx.fail(e.line, "duplicate end effector name '" + e.name + "'");
    if (links.count(e.name)) ctx.fail(e.line, "'" + e.name + "' is both a link and an end effector");
  }
  std::unordered_map<std::string, int> ee_attached;
  std::set<std::string> base_names;
  for (const Base& b : chain.bases) {
    if (!base_names.insert(b.name).second) ctx.fail(b.line, "duplicate base '" + b.name + "'");
    check_attribute(ctx, b.line, "base '" + b.name + "'", b.attribute);
    if (ees.count(b.name)) {
      ++ee_attached[b.name];
    } else if (!links.count(b.name)) {
      ctx.fail(b.line, "base '" + b.name + "': no link or end effector of that name");
    }
  }
  for (const Link& l : chain.links) {
    std::set<std::string> seen;
    for (const Successor& s : l.successors) {
      const int line = s.line ? s.line : l.line;
      if (s.name == l.name) ctx.fail(line, "link '" + l.name + "' names itself as successor");
      if (!seen.insert(s.name).second)
        ctx.fail(line, "link '" + l.name + "': successor '" + s.name + "' listed twice");
      if (ees.count(s.name)) {
        ++ee_attached[s.name];
      } else if (!links.count(s.name)) {
        ctx.fail(line, "link '" + l.name + "': unknown successor '" + s.name + "'");
      }
      if (s.closure != "point" && s.closure != "fixed")
        ctx.fail(line, "link '" + l.name + "': successor '" + s.name + "': closure '" + s.closure +
                           "' (expected point or fixed)");
    }
  }
  for (const EndEffector& e : chain.end_effectors) {
    const int n = ee_attached[e.name];
    if (n == 0) ctx.fail(e.line, "end effector '" + e.name + "' is not attached to a link or base");
    if (n > 1) ctx.fail(e.line, "end effector '" + e.name + "' is attached " + std::to_string(n) + " times");
  }
}

Eigen::Matrix3d inertia_matrix(const Inertial& in) {
  const auto& I = in.inertia;  // ixx iyy izz ixy ixz iyz
  Eigen::Matrix3d M;
  M << I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2];
  const Eigen::Matrix3d R = in.origin.transform().linear();
  return R * M * R.transpose();
}

// ---- The steps of compile(), in order ----------------------------------------------------

// Every element on its own: names, numbers, limits, inertias, geometry.
void check_elements(const Context& ctx, const Chain& chain) {
  if (chain.bases.empty()) ctx.fail(0, "chain '" + chain.name + "' has no base");
  check_names(ctx, chain);
  for (const Link& l : chain.links) check_link(ctx, l);
}

// The spanning tree: shortest paths from the bases (the paper's Theorem 4), which must reach
// every link.
detail::ShortestPaths spanning_tree(const Context& ctx, const Chain& chain, const detail::AttachmentGraph& graph) {
  detail::ShortestPaths sp = detail::shortest_paths(graph);
  for (int i = 0; i < graph.nlinks; ++i)
    if (sp.depth[graph.link_node(i)] < 0)
      ctx.fail(chain.links[i].line, "link '" + chain.links[i].name + "' has no path to a base");
  return sp;
}

// Bodies: depth-first preorder over the spanning tree of shortest paths, so that every
// subtree is a contiguous range of bodies. Returns the body of each link.
std::vector<int> add_bodies(const Chain& chain, const detail::AttachmentGraph& graph, const detail::ShortestPaths& sp,
                            Model& m) {
  std::vector<std::vector<int>> children(graph.nbases + graph.nlinks);
  for (int node = 0; node < graph.nbases + graph.nlinks; ++node)
    for (const auto& e : graph.out[node])
      if (sp.parent[e.to] == node && sp.successor[e.to] == e.successor) children[node].push_back(e.to);
  std::vector<int> body_of_link(graph.nlinks, -1);
  std::function<void(int, int)> visit = [&](int node, int parent_body) {
    const int li = node - graph.nbases;
    const Link& l = chain.links[li];
    Body b;
    b.name = l.name;
    b.parent = parent_body;
    b.source_link = li;
    const int pnode = sp.parent[node];
    b.X_PJ = graph.is_base(pnode)
                 ? chain.bases[pnode].attribute.transform()
                 : chain.links[pnode - graph.nbases].successors[sp.successor[node]].attribute.transform();
    if (l.ext.inertial) {
      b.mass = l.ext.inertial->mass;
      b.com = l.ext.inertial->origin.xyz;
      b.inertia = inertia_matrix(*l.ext.inertial);
    }
    b.X_PJ_translation_only = b.X_PJ.linear() == Eigen::Matrix3d::Identity();
    body_of_link[li] = static_cast<int>(m.bodies.size());
    m.bodies.push_back(b);
    m.visual.push_back(l.ext.visual);
    m.collision.push_back(l.ext.collision);
    const int self = body_of_link[li];
    for (int c : children[node]) visit(c, self);
  };
  for (int b = 0; b < graph.nbases; ++b)
    for (int c : children[b]) visit(c, -1);
  return body_of_link;
}

// Joints with coordinates, in body order.
void add_joints(const Context& ctx, const Chain& chain, Model& m) {
  for (int bi = 0; bi < static_cast<int>(m.bodies.size()); ++bi) {
    const Link& l = chain.links[m.bodies[bi].source_link];
    if (l.joint.type == JointType::Fixed) continue;
    JointInfo j;
    j.name = l.joint_name();
    j.body = bi;
    j.type = l.joint.type;
    j.axis = l.joint.type == JointType::Floating ? Eigen::Vector3d::UnitZ() : l.joint.axis.normalized();
    for (int k = 0; k < 3; ++k)
      if (std::abs(std::abs(j.axis[k]) - 1) < 1e-15 && j.axis.norm() - std::abs(j.axis[k]) < 1e-15) {
        j.axis_index = k;
        j.axis_sign = j.axis[k] > 0 ? 1 : -1;
        j.axis = Eigen::Vector3d::Zero();
        j.axis[k] = j.axis_sign;  // exactly
      }
    j.nq = j.type == JointType::Floating ? 7 : 1;
    j.nv = j.type == JointType::Floating ? 6 : 1;
    j.iq_all = m.nq_all;
    j.iv_all = m.nv_all;
    m.nq_all += j.nq;
    m.nv_all += j.nv;
    const Limits& lim = l.ext.limits;
    if (j.type == JointType::Revolute || j.type == JointType::Prismatic) {
      j.lower = lim.lower.value_or(-kInf);
      j.upper = lim.upper.value_or(kInf);
    }
    j.velocity = lim.velocity.value_or(kInf);
    j.acceleration = lim.acceleration.value_or(kInf);
    j.jerk = lim.jerk.value_or(kInf);
    j.effort = lim.effort.value_or(kInf);
    j.initial = l.value;
    j.elastic = l.joint.elastic;
    j.damping = l.joint.dynamics.damping;
    j.friction = l.joint.dynamics.friction;
    j.armature = l.joint.dynamics.armature;
    if (l.depends.empty() && (l.value < j.lower || l.value > j.upper))
      warn(ctx.where(l.line) + ": link '" + l.name + "': value " + format_number(l.value) +
           " is outside its limits [" + format_number(j.lower) + ", " + format_number(j.upper) + "]");
    m.bodies[bi].joint = static_cast<int>(m.joints.size());
    m.joints.push_back(j);
  }
}

// Dependencies: the joints each dependent joint reads, checked (by joint index, per joint).
std::vector<std::vector<int>> dependency_inputs(const Context& ctx, const Chain& chain,
                                                const detail::AttachmentGraph& graph, const Model& m) {
  std::vector<int> link_joint(chain.links.size(), -1);
  for (int ji = 0; ji < static_cast<int>(m.joints.size()); ++ji)
    link_joint[m.bodies[m.joints[ji].body].source_link] = ji;
  std::vector<std::vector<int>> deps(m.joints.size());
  for (int li = 0; li < graph.nlinks; ++li) {
    const Link& l = chain.links[li];
    if (l.depends.empty()) continue;
    const std::string el = "link '" + l.name + "'";
    if (!is_scalar(l.joint.type))
      ctx.fail(l.line, el + ": a " + std::string(to_string(l.joint.type)) + " joint cannot depend on others");
    for (const std::string& name : l.depends.on) {
      auto it = graph.link_index.find(name);
      if (it == graph.link_index.end()) ctx.fail(l.line, el + ": dependency on unknown link '" + name + "'");
      const int ji = link_joint[it->second];
      if (ji < 0 || !is_scalar(m.joints[ji].type))
        ctx.fail(l.line, el + ": depends on link '" + name + "', which has no revolute, continuous or prismatic joint");
      if (it->second == li) ctx.fail(l.line, el + ": depends on itself");
      deps[link_joint[li]].push_back(ji);
    }
    if (l.depends.is_linear_form() && l.depends.on.size() != 1)
      ctx.fail(l.line, el + ": a dependency without 'fn' needs exactly one input, has " +
                           std::to_string(l.depends.on.size()));
  }
  return deps;
}

// Topological order of dependent joints (depth first, cycle detection), so that inputs are
// evaluated first.
std::vector<int> evaluation_order(const Context& ctx, const Chain& chain, const Model& m,
                                  const std::vector<std::vector<int>>& deps) {
  std::vector<int> state(m.joints.size(), 0);  // 0 new, 1 on stack, 2 done
  std::vector<int> order, stack;
  std::function<void(int)> dfs = [&](int ji) {
    if (state[ji] == 2) return;
    if (state[ji] == 1) {
      std::string cycle;
      auto start = std::find(stack.begin(), stack.end(), ji);
      for (auto it = start; it != stack.end(); ++it) cycle += "'" + m.joints[*it].name + "' -> ";
      cycle += "'" + m.joints[ji].name + "'";
      const Link& l = chain.links[m.bodies[m.joints[ji].body].source_link];
      ctx.fail(l.line, "dependency cycle: " + cycle);
    }
    state[ji] = 1;
    stack.push_back(ji);
    for (int d : deps[ji]) dfs(d);
    stack.pop_back();
    state[ji] = 2;
    if (!deps[ji].empty()) order.push_back(ji);
  };
  for (int ji = 0; ji < static_cast<int>(m.joints.size()); ++ji) dfs(ji);
  return order;
}

// One coupling per dependent joint, in evaluation order.
void add_couplings(const Context& ctx, const Chain& chain, const std::vector<std::vector<int>>& deps,
                   const std::vector<int>& order, Model& m) {
  for (int ji : order) {
    const Link& l = chain.links[m.bodies[m.joints[ji].body].source_link];
    Coupling c;
    c.joint = ji;
    c.inputs = deps[ji];
    if (l.depends.is_linear_form()) {
      c.linear = true;
      c.multiplier = l.depends.multiplier;
      c.offset = l.depends.offset;
    } else {
      c.fn = l.depends.fn;
      detail::Expression e(c.fn, l.depends.on, ctx.where(l.line) + ": link '" + l.name + "'");
      // An expression that is affine in its one input is handled exactly, like a mimic.
      if (const auto lin = detail::affine_form(e)) {
        c.linear = true;
        c.multiplier = lin->first;
        c.offset = lin->second;
      }
    }
    m.joints[ji].coupling = static_cast<int>(m.couplings.size());
    m.couplings.push_back(c);
  }
}

// Limits of a dependent joint that its coupling can never satisfy (real URDFs have them: the
// Robotiq 2F-85's inner finger joints mimic with multiplier -1 but are limited to [0, 0.88])
// would freeze the chain; URDF tools ignore them, and so do we, with a warning.
void drop_unsatisfiable_limits(const Context& ctx, const Chain& chain, Model& m) {
  for (const Coupling& c : m.couplings) {
    if (!c.linear) continue;
    JointInfo& d = m.joints[c.joint];
    const JointInfo& in = m.joints[c.inputs[0]];
    if (!std::isfinite(in.lower) || !std::isfinite(in.upper) || in.upper <= in.lower) continue;
    if (!std::isfinite(d.lower) && !std::isfinite(d.upper)) continue;
    double a = c.multiplier * in.lower + c.offset, b = c.multiplier * in.upper + c.offset;
    if (a > b) std::swap(a, b);
    const double overlap = std::min(b, d.upper) - std::max(a, d.lower);
    if (overlap > 1e-9 * std::max(1.0, b - a)) continue;
    const Link& l = chain.links[m.bodies[d.body].source_link];
    warn(ctx.where(l.line) + ": joint '" + d.name + "': limits [" + format_number(d.lower) + ", " +
         format_number(d.upper) + "] cannot hold while it follows '" + in.name + "' (values [" + format_number(a) +
         ", " + format_number(b) + "]); its position limits are ignored");
    d.lower = -kInf;
    d.upper = kInf;
  }
}

// The independent coordinates (the joints without a coupling) and their initial values.
void number_coordinates(Model& m) {
  for (int ji = 0; ji < static_cast<int>(m.joints.size()); ++ji) {
    JointInfo& j = m.joints[ji];
    if (j.coupling >= 0) continue;
    j.iq = m.nq;
    j.iv = m.nv;
    m.nq += j.nq;
    m.nv += j.nv;
    m.independent.push_back(ji);
  }
  for (int ji = 0; ji < static_cast<int>(m.joints.size()); ++ji)
    if (m.joints[ji].elastic) {
      m.joints[ji].motor = static_cast<int>(m.motors.size());
      m.motors.push_back(ji);
    }
  m.q_initial = Eigen::VectorXd::Zero(m.nq);
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    if (j.type == JointType::Floating) {
      m.q_initial[j.iq + 3] = 1;
    } else {
      m.q_initial[j.iq] = j.initial;
    }
  }
}

// Loop closures: every attachment that the spanning tree did not use.
void add_closures(const Chain& chain, const detail::AttachmentGraph& graph, const detail::ShortestPaths& sp,
                  const std::vector<int>& body_of_link, Model& m) {
  for (int node = 0; node < graph.nbases + graph.nlinks; ++node)
    for (const auto& e : graph.out[node]) {
      if (sp.parent[e.to] == node && sp.successor[e.to] == e.successor) continue;
      LoopClosure lc;
      lc.body_b = body_of_link[e.to - graph.nbases];
      if (graph.is_base(node)) {
        lc.body_a = -1;
        lc.X_AF = chain.bases[node].attribute.transform();
      } else {
        const Successor& s = chain.links[node - graph.nbases].successors[e.successor];
        lc.body_a = body_of_link[node - graph.nbases];
        lc.X_AF = s.attribute.transform();
        lc.fixed = s.closure == "fixed";
      }
      m.closures.push_back(lc);
    }
}

// End effectors: frames fixed to the body (or base) that carries them.
void add_frames(const Chain& chain, const detail::AttachmentGraph& graph, const std::vector<int>& body_of_link,
                Model& m) {
  for (const EndEffector& e : chain.end_effectors) {
    FrameInfo f;
    f.name = e.name;
    f.kind = e.kind;
    for (const Base& b : chain.bases)
      if (b.name == e.name) f.X_BF = b.attribute.transform();
    for (int li = 0; li < graph.nlinks; ++li)
      for (const Successor& s : chain.links[li].successors)
        if (s.name == e.name) {
          f.body = body_of_link[li];
          f.X_BF = s.attribute.transform();
        }
    m.frames.push_back(f);
  }
}

// Expressions must evaluate to finite values at the initial configuration.
// The robot file's pairs left out of self-collision, as bodies.
void add_collision_ignore(const Context& ctx, const Chain& chain, Model& m) {
  for (const Link& l : chain.links)
    for (const std::string& other : l.ext.collision_ignore) {
      const int a = m.body_index(l.name), b = m.body_index(other);
      if (b < 0) ctx.fail(l.line, "link '" + l.name + "': collision ignore: no link '" + other + "'");
      if (a >= 0) m.collision_ignore.emplace_back(a, b);
    }
}

void check_initial_couplings(const Context& ctx, const Chain& chain, const Model& m) {
  Data data(m);
  expand_dependent(m, data, m.q_initial);
  for (const Coupling& c : m.couplings) {
    const double v = data.q_all[m.joints[c.joint].iq_all];
    if (!std::isfinite(v)) {
      const Link& l = chain.links[m.bodies[m.joints[c.joint].body].source_link];
      ctx.fail(l.line, "link '" + l.name + "': dependency gives " + format_number(v) +
                           " at the initial configuration");
    }
  }
}

}  // namespace

Model compile(const Chain& chain) {
  const Context ctx{chain};
  // Bounded work for any input: no robot has this many links, and a file that claims it
  // (a generated or corrupt one) is refused before the graph work.
  constexpr std::size_t kMaxLinks = 100000;
  if (chain.links.size() > kMaxLinks)
    throw Error((chain.source.empty() ? chain.name : chain.source) + ": " + std::to_string(chain.links.size()) +
                " links are over the limit of " + std::to_string(kMaxLinks));
  check_elements(ctx, chain);
  const detail::AttachmentGraph graph = detail::build_graph(chain);
  const detail::ShortestPaths sp = spanning_tree(ctx, chain, graph);

  Model m;
  m.name = chain.name;
  m.source = chain.source;
  const std::vector<int> body_of_link = add_bodies(chain, graph, sp, m);
  add_joints(ctx, chain, m);
  const std::vector<std::vector<int>> deps = dependency_inputs(ctx, chain, graph, m);
  add_couplings(ctx, chain, deps, evaluation_order(ctx, chain, m, deps), m);
  drop_unsatisfiable_limits(ctx, chain, m);
  number_coordinates(m);
  add_closures(chain, graph, sp, body_of_link, m);
  add_frames(chain, graph, body_of_link, m);
  add_collision_ignore(ctx, chain, m);
  m.classification = classify(chain);
  m.open_chains = decompose(chain);
  check_initial_couplings(ctx, chain, m);
  return m;
}

int Model::body_index(const std::string& n) const {
  for (int i = 0; i < static_cast<int>(bodies.size()); ++i)
    if (bodies[i].name == n) return i;
  return -1;
}

int Model::frame_index(const std::string& n) const {
  for (int i = 0; i < static_cast<int>(frames.size()); ++i)
    if (frames[i].name == n) return i;
  return -1;
}

int Model::joint_index(const std::string& n) const {
  for (int i = 0; i < static_cast<int>(joints.size()); ++i)
    if (joints[i].name == n) return i;
  for (int i = 0; i < static_cast<int>(joints.size()); ++i)
    if (bodies[joints[i].body].name == n) return i;
  return -1;
}

namespace {

std::string context_of(const Model& model, const std::string& context) {
  return !context.empty() ? context : !model.source.empty() ? model.source : model.name;
}

std::vector<std::string> body_names(const Model& model) {
  std::vector<std::string> names;
  for (const Body& b : model.bodies) names.push_back(b.name);
  return names;
}

std::vector<std::string> joint_names(const Model& model) {
  std::vector<std::string> names;
  for (const JointInfo& j : model.joints) names.push_back(j.name);
  return names;
}

}  // namespace

int require_body(const Model& model, const std::string& name, const std::string& context) {
  const int b = model.body_index(name);
  if (b >= 0) return b;
  throw Error(context_of(model, context) + ": " + unknown_name("link", name, body_names(model)));
}

// Declared in kinematics.hpp (FrameId lives there); here beside the other checked lookups.
FrameId require_frame(const Model& model, const std::string& name, const std::string& context) {
  const FrameId f = find_frame(model, name);
  if (f.valid()) return f;
  std::vector<std::string> names = body_names(model);
  for (const FrameInfo& fr : model.frames) names.push_back(fr.name);
  throw Error(context_of(model, context) + ": " + unknown_name("link or end effector", name, names));
}

int require_joint(const Model& model, const std::string& name, const std::string& context) {
  const int j = model.joint_index(name);
  if (j >= 0) return j;
  throw Error(context_of(model, context) + ": " + unknown_name("joint", name, joint_names(model)));
}

int require_coordinate(const Model& model, const std::string& name, const std::string& context) {
  const int j = require_joint(model, name, context);
  const JointInfo& ji = model.joints[j];
  if (ji.iq < 0)
    throw Error(context_of(model, context) + ": joint '" + name + "' depends on others; command the joints it follows");
  if (ji.nq != 1) throw Error(context_of(model, context) + ": joint '" + name + "' is floating; it cannot be commanded by name");
  return ji.iq;
}

}  // namespace klimt
