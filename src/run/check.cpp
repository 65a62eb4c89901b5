// klimt check (check.hpp): the deeper checks behind a robot, scene or sweep file.
#include "klimt/check.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <map>
#include <random>
#include <set>

#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/render.hpp"
#include "klimt/scene.hpp"

namespace klimt {
namespace {

// Meshes: read by the project's loader (the one the renderer uses; the simulator's hull reads the
// same file after the same file checks), then their triangles and their scale.
void check_mesh(const Geometry& g, const std::string& where, std::set<std::string>& seen, CheckReport& r) {
  const std::string key = g.mesh_path + "|" + format_number(g.scale.x()) + "," + format_number(g.scale.y()) + "," +
                          format_number(g.scale.z());
  if (!seen.insert(key).second) return;
  if (g.mesh_path.empty()) {
    r.errors.push_back(where + ": mesh '" + g.mesh_uri + "' was not resolved to a file");
    return;
  }
  render::MeshHandle m;
  try {
    m = render::load_mesh(g.mesh_path, g.scale);
  } catch (const Error& e) {
    r.errors.push_back(where + ": " + e.what());
    return;
  }
  const std::size_t n = m->triangles();
  std::size_t degenerate = 0;
  for (const render::Vertex& v : m->vertices)
    for (float c : v.position)
      if (!std::isfinite(c)) {
        r.errors.push_back(where + ": mesh " + g.mesh_path + " has a vertex that is not finite");
        return;
      }
  for (std::size_t t = 0; t < n; ++t) {
    const std::uint32_t* i = &m->indices[3 * t];
    if (i[0] >= m->vertices.size() || i[1] >= m->vertices.size() || i[2] >= m->vertices.size()) {
      r.errors.push_back(where + ": mesh " + g.mesh_path + ": triangle " + std::to_string(t) + " refers to a vertex that does not exist");
      return;
    }
    auto p = [&](int k) {
      const float* q = m->vertices[i[k]].position;
      return Eigen::Vector3d(q[0], q[1], q[2]);
    };
    if ((p(1) - p(0)).cross(p(2) - p(0)).norm() <= 1e-18) ++degenerate;
  }
  if (n == 0 || degenerate == n) {
    r.errors.push_back(where + ": mesh " + g.mesh_path + " has no triangle of non-zero area");
    return;
  }
  if (degenerate * 10 > n)
    r.warnings.push_back(where + ": mesh " + g.mesh_path + ": " + std::to_string(degenerate) + " of " + std::to_string(n) +
                         " triangles have no area");
  // A link is millimetres to metres: a mesh in millimetres without its scale is 1000 times too big.
  const double extent = m->bounds.sizes().maxCoeff();
  if (extent > 20)
    r.warnings.push_back(where + ": mesh " + g.mesh_path + " is " + format_number(extent) +
                         " m across (in millimetres without scale=\"0.001\"?)");
  else if (extent < 1e-4)
    r.warnings.push_back(where + ": mesh " + g.mesh_path + " is " + format_number(extent) + " m across (a scale too small?)");
}

// Mass properties: a positive definite inertia whose principal moments obey the triangle
// inequality (a physical body); a massive link with no inertia at all is only a point.
void check_inertia(const Body& b, const std::string& where, CheckReport& r) {
  if (b.mass <= 0 || b.inertia_defaulted) return;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(b.inertia);
  const Eigen::Vector3d l = es.eigenvalues();  // ascending
  const double scale = std::max(1e-30, l.cwiseAbs().maxCoeff());
  if (l[0] <= 1e-12 * scale) {
    r.warnings.push_back(where + ": inertia is not positive definite (principal moments " + format_number(l[0]) + ", " +
                         format_number(l[1]) + ", " + format_number(l[2]) + ")");
    return;
  }
  if (l[0] + l[1] < l[2] * (1 - 1e-9))
    r.warnings.push_back(where + ": principal moments " + format_number(l[0]) + ", " + format_number(l[1]) + ", " +
                         format_number(l[2]) + " violate the triangle inequality (no rigid body has them)");
}

// Couplings over the limits: the independent coordinates at the corners of their limit box (up
// to 10 of them; others at mid-range), at mid-range and at 256 random points inside; every
// coordinate and every pose must come out finite. Unlimited revolute joints span [-pi, pi],
// unlimited prismatic ones [-1, 1] m.
void check_couplings(const Model& m, const std::string& context, CheckReport& r) {
  if (m.couplings.empty()) return;
  Eigen::VectorXd lo = m.q_initial, hi = m.q_initial;
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    if (j.nq != 1) continue;
    const double span = j.type == JointType::Prismatic ? 1.0 : M_PI;
    lo[j.iq] = std::isfinite(j.lower) ? j.lower : -span;
    hi[j.iq] = std::isfinite(j.upper) ? j.upper : span;
  }
  std::vector<Eigen::VectorXd> points;
  points.push_back((lo + hi) / 2);
  const int n = std::min<int>(static_cast<int>(m.independent.size()), 10);
  for (int mask = 0; mask < (1 << n); ++mask) {
    Eigen::VectorXd q = (lo + hi) / 2;
    for (int k = 0; k < n; ++k) {
      const JointInfo& j = m.joints[m.independent[k]];
      if (j.nq == 1) q[j.iq] = (mask >> k) & 1 ? hi[j.iq] : lo[j.iq];
    }
    points.push_back(q);
  }
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0, 1);
  for (int s = 0; s < 256; ++s) {
    Eigen::VectorXd q = lo;
    for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = lo[i] + u(rng) * (hi[i] - lo[i]);
    points.push_back(q);
  }
  Data d(m);
  std::set<int> reported;
  for (const Eigen::VectorXd& q : points) {
    fk(m, d, q);
    for (const Coupling& c : m.couplings) {
      const JointInfo& j = m.joints[c.joint];
      if (std::isfinite(d.q_all[j.iq_all]) || reported.count(c.joint)) continue;
      reported.insert(c.joint);
      std::string at;
      for (int in : c.inputs)
        at += (at.empty() ? "" : ", ") + m.joints[in].name + " = " + format_number(d.q_all[m.joints[in].iq_all]);
      r.errors.push_back(context + ": joint '" + j.name + "': its coupling " +
                         (c.fn.empty() ? "(linear)" : "'" + c.fn + "'") + " gives " + format_number(d.q_all[j.iq_all]) +
                         " at " + at + " (inside the limits)");
    }
  }
}

}  // namespace

void check_model(const Model& m, const std::string& context, CheckReport& r) {
  std::set<std::string> seen;
  for (std::size_t b = 0; b < m.bodies.size(); ++b) {
    const std::string where = context + ": link '" + m.bodies[b].name + "'";
    for (const Geometry& g : m.visual[b])
      if (g.kind == Geometry::Kind::Mesh) check_mesh(g, where + " visual", seen, r);
    for (const Geometry& g : m.collision[b])
      if (g.kind == Geometry::Kind::Mesh) check_mesh(g, where + " collision", seen, r);
    check_inertia(m.bodies[b], where, r);
  }
  check_couplings(m, context, r);
  r.summary = "'" + m.name + "', " + std::to_string(m.nv) + " independent dof, " + std::to_string(m.joints.size()) +
              " joints, " + std::to_string(m.couplings.size()) + " dependent, " + std::to_string(seen.size()) + " meshes";
}

CheckReport check_robot_file(const std::string& path, const LoadOptions& options) {
  CheckReport r;
  // The readers' warnings (defaulted inertia, ignored limits) belong to the report, not stderr.
  WarningHandler previous = set_warning_handler([&r](const std::string& w) { r.warnings.push_back(w); });
  try {
    const Model m = compile(load_robot(path, options));
    check_model(m, path, r);
  } catch (const Error& e) {
    r.errors.push_back(e.what());
  }
  set_warning_handler(previous);
  return r;
}

CheckReport check_scene_file(const std::string& path, const LoadOptions& options) {
  CheckReport r;
  WarningHandler previous = set_warning_handler([&r](const std::string& w) { r.warnings.push_back(w); });
  try {
    const Scene s = read_scene(path);
    const Assembly a = assemble(s, options);
    const ScenePlan p = plan_scene(s, a);
    check_model(a.model, path, r);
    std::set<std::string> seen;
    for (const SceneObject& o : s.objects)
      if (o.spec.geometry.kind == Geometry::Kind::Mesh) check_mesh(o.spec.geometry, o.where + ": object '" + o.spec.name + "'", seen, r);
    char planned[32];
    std::snprintf(planned, sizeof planned, "%.2f", p.duration);
    r.summary = "'" + s.name + "': " + std::to_string(s.robots.size()) + " robots, " + std::to_string(a.model.nv) +
                " independent joints, " + std::to_string(s.objects.size()) + " objects, " +
                std::to_string(s.program.size()) + " program entries, " + planned + " s planned; " + r.summary;
  } catch (const Error& e) {
    r.errors.push_back(e.what());
  }
  set_warning_handler(previous);
  return r;
}

}  // namespace klimt
