#include "sim/collision_query.hpp"

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "sim/shapes.hpp"

namespace klimt::sim {
namespace {

btTransform to_bt(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  const Eigen::Vector3d p = X.translation();
  return btTransform(btQuaternion(q.x(), q.y(), q.z(), q.w()), btVector3(p.x(), p.y(), p.z()));
}

// User index 2 of a collision object: what it is; user index 1: which body or object.
constexpr int kBody = 1, kObject = 2, kGround = 3;

// The broad phase tests only the pairs a query asks for (and never two static shapes, nor a body
// and its parent, which Bullet's multibody never collides either).
struct PairFilter : btOverlapFilterCallback {
  const Model* model = nullptr;
  const CollisionQuery::Pairs* pairs = nullptr;
  const std::vector<int>* tree = nullptr;
  const std::vector<bool>* moves = nullptr;
  bool needBroadphaseCollision(btBroadphaseProxy* p0, btBroadphaseProxy* p1) const override {
    const auto* a = static_cast<const btCollisionObject*>(p0->m_clientObject);
    const auto* b = static_cast<const btCollisionObject*>(p1->m_clientObject);
    if (a->getUserIndex2() != kBody) std::swap(a, b);
    if (a->getUserIndex2() != kBody) return false;
    const int i = a->getUserIndex();
    switch (b->getUserIndex2()) {
      case kBody: {
        const int k = b->getUserIndex();
        if (model->bodies[i].parent == k || model->bodies[k].parent == i) return false;
        if ((*tree)[i] != (*tree)[k]) return pairs->between_trees;
        const size_t n = model->bodies.size();
        return pairs->self && (pairs->ignore.empty() || !pairs->ignore[i * n + k]);
      }
      case kObject: return pairs->objects && (!pairs->moving_only || (*moves)[i]);
      default: return pairs->ground && (!pairs->moving_only || (*moves)[i]);
    }
  }
};

}  // namespace

struct CollisionQuery::Impl {
  Impl(const Model& m, Pairs p) : model(m), pairs(std::move(p)), data(m) {}
  const Model& model;
  const Pairs pairs;
  Data data;
  std::vector<int> tree;           // per body: its tree under the world
  std::vector<bool> moves;         // per body: a joint moves it
  std::vector<bool> has_shape;
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  PairFilter filter;
  std::unique_ptr<btCollisionWorld> world;
  ShapeStore shapes;
  std::vector<std::unique_ptr<btCollisionObject>> objects;  // the bodies first, in order
  std::vector<std::string> object_names;                    // of the static objects
  std::unique_ptr<btStaticPlaneShape> ground_shape;

  btCollisionObject* add(btCollisionShape* shape, const Eigen::Isometry3d& pose, int kind, int index) {
    auto o = std::make_unique<btCollisionObject>();
    o->setCollisionShape(shape);
    o->setWorldTransform(to_bt(pose));
    o->setUserIndex(index);
    o->setUserIndex2(kind);
    world->addCollisionObject(o.get());
    objects.push_back(std::move(o));
    return objects.back().get();
  }
};

CollisionQuery::CollisionQuery(const Model& model, Pairs pairs) : impl_(std::make_unique<Impl>(model, std::move(pairs))) {
  Impl& s = *impl_;
  const int n = static_cast<int>(model.bodies.size());
  if (!s.pairs.ignore.empty() && s.pairs.ignore.size() != static_cast<size_t>(n) * n)
    throw Error("CollisionQuery: the ignored pairs are not a matrix of the model's " + std::to_string(n) + " bodies");
  s.filter.model = &model;
  s.filter.pairs = &s.pairs;
  s.filter.tree = &s.tree;
  s.filter.moves = &s.moves;
  s.world = std::make_unique<btCollisionWorld>(&s.dispatcher, &s.broadphase, &s.config);
  s.broadphase.getOverlappingPairCache()->setOverlapFilterCallback(&s.filter);
  s.tree.resize(n);
  s.moves.resize(n);
  s.has_shape.resize(n);
  int trees = 0;
  for (int b = 0; b < n; ++b) {
    const Body& body = model.bodies[b];
    s.tree[b] = body.parent < 0 ? trees++ : s.tree[body.parent];
    s.moves[b] = body.joint >= 0 || (body.parent >= 0 && s.moves[body.parent]);
    const std::vector<Geometry>& geometry = !model.collision[b].empty() ? model.collision[b] : model.visual[b];
    btCompoundShape* compound = s.shapes.compound();
    for (const Geometry& g : geometry)
      s.shapes.add(compound, to_bt(g.origin.transform()), g, model.source + ": link '" + body.name + "'");
    s.has_shape[b] = compound->getNumChildShapes() > 0;
    // A body without shapes still takes its place (index = body); it never touches anything.
    if (!s.has_shape[b]) compound->addChildShape(btTransform::getIdentity(), s.shapes.placeholder());
    btCollisionObject* o = s.add(compound, Eigen::Isometry3d::Identity(), kBody, b);
    if (!s.has_shape[b]) o->setActivationState(DISABLE_SIMULATION);
  }
  set_configuration(model.q_initial);
}

CollisionQuery::~CollisionQuery() {
  for (auto& o : impl_->objects) impl_->world->removeCollisionObject(o.get());
}

void CollisionQuery::add_object(const std::string& name, const Geometry& geometry, const Eigen::Isometry3d& pose) {
  Impl& s = *impl_;
  Geometry g = geometry;
  g.origin = Origin{};
  s.add(s.shapes.make(g, "object '" + name + "'"), pose, kObject, static_cast<int>(s.object_names.size()));
  s.object_names.push_back(name);
}

void CollisionQuery::add_ground(double height) {
  Impl& s = *impl_;
  s.ground_shape = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), height);
  s.add(s.ground_shape.get(), Eigen::Isometry3d::Identity(), kGround, 0);
}

void CollisionQuery::set_configuration(const Eigen::Ref<const Eigen::VectorXd>& q) {
  Impl& s = *impl_;
  if (q.size() != s.model.nq)
    throw Error("CollisionQuery::set_configuration: q has " + std::to_string(q.size()) + " entries, the model '" +
                s.model.name + "' has nq = " + std::to_string(s.model.nq));
  fk(s.model, s.data, q);
  for (size_t b = 0; b < s.model.bodies.size(); ++b) s.objects[b]->setWorldTransform(to_bt(s.data.X_WB[b]));
}

std::vector<Penetration> CollisionQuery::penetrations(double tolerance) {
  Impl& s = *impl_;
  // Contact points persist in Bullet's manifolds from one configuration to the next: start afresh.
  for (int k = 0; k < s.dispatcher.getNumManifolds(); ++k) s.dispatcher.getManifoldByIndexInternal(k)->clearManifold();
  s.world->performDiscreteCollisionDetection();
  std::vector<Penetration> out;
  for (int k = 0; k < s.dispatcher.getNumManifolds(); ++k) {
    const btPersistentManifold* m = s.dispatcher.getManifoldByIndexInternal(k);
    double deepest = -std::numeric_limits<double>::infinity();
    for (int p = 0; p < m->getNumContacts(); ++p) deepest = std::max(deepest, -m->getContactPoint(p).getDistance());
    if (!(deepest > tolerance)) continue;
    const btCollisionObject* a = m->getBody0();
    const btCollisionObject* b = m->getBody1();
    if (a->getUserIndex2() != kBody) std::swap(a, b);
    Penetration pen;
    pen.body_a = a->getUserIndex();
    pen.depth = deepest;
    if (!s.has_shape[pen.body_a]) continue;
    if (b->getUserIndex2() == kBody) {
      pen.body_b = b->getUserIndex();
      if (!s.has_shape[pen.body_b]) continue;
      if (pen.body_a > pen.body_b) std::swap(pen.body_a, pen.body_b);
    } else if (b->getUserIndex2() == kGround) {
      pen.ground = true;
    } else {
      pen.object = s.object_names[b->getUserIndex()];
    }
    out.push_back(std::move(pen));
  }
  std::sort(out.begin(), out.end(), [](const Penetration& x, const Penetration& y) { return x.depth > y.depth; });
  return out;
}

void exclude_loop(const Model& model, int body_a, int body_b, std::vector<char>& pairs) {
  const size_t n = model.bodies.size();
  std::vector<int> up_a, up_b;  // a and its ancestors, b and its
  for (int i = body_a; i >= 0; i = model.bodies[i].parent) up_a.push_back(i);
  for (int i = body_b; i >= 0; i = model.bodies[i].parent) up_b.push_back(i);
  // Off the common ancestors: what is left of each list is its side of the loop.
  while (!up_a.empty() && !up_b.empty() && up_a.back() == up_b.back()) {
    up_a.pop_back();
    up_b.pop_back();
  }
  up_a.insert(up_a.end(), up_b.begin(), up_b.end());
  for (int i : up_a)
    for (int k : up_a)
      if (i != k) pairs[i * n + k] = 1;
}

std::vector<char> self_collision_exclusions(const Model& model, double tolerance) {
  const int n = static_cast<int>(model.bodies.size());
  std::vector<char> out(static_cast<size_t>(n) * n, 0);
  auto exclude = [&](int a, int b) {
    if (a >= 0 && b >= 0 && a != b) out[static_cast<size_t>(a) * n + b] = out[static_cast<size_t>(b) * n + a] = 1;
  };
  // Touching in the initial configuration.
  {
    CollisionQuery::Pairs self;
    self.self = true;
    CollisionQuery query(model, self);
    for (const Penetration& p : query.penetrations(tolerance)) exclude(p.body_a, p.body_b);
  }
  // One joint apart, counting bodies fixed to each other as one (Bullet leaves out only a link
  // and its parent): minitaur's chassis plates, fixed to its trunk, hold the upper legs' motors.
  std::vector<int> rigid(n);  // the body each is fixed to, through fixed joints
  for (int i = 0; i < n; ++i) {
    int r = i;
    while (model.bodies[r].joint < 0 && model.bodies[r].parent >= 0) r = model.bodies[r].parent;
    rigid[i] = r;
  }
  const auto carried_by = [&](int child, int parent) {
    const int p = model.bodies[rigid[child]].parent;
    return p >= 0 && rigid[p] == rigid[parent];
  };
  for (int i = 0; i < n; ++i)
    for (int k = i + 1; k < n; ++k)
      if (rigid[i] == rigid[k] || carried_by(i, k) || carried_by(k, i)) exclude(i, k);
  for (const LoopClosure& c : model.closures) exclude_loop(model, c.body_a, c.body_b, out);
  for (const auto& [a, b] : model.collision_ignore) exclude(a, b);
  // The links that coupled joints move (a gripper's fingers on its mimic joints), with what is
  // fixed to them: one mechanism, whose parts the coupling moves together (the real linkage's
  // pins hold them where their meshes meet). Union-find over the bodies of coupled joints.
  std::vector<int> group(n);
  std::vector<char> coupled(n, 0);
  for (int i = 0; i < n; ++i) group[i] = i;
  const auto find = [&](int i) {
    while (group[i] != i) i = group[i] = group[group[i]];
    return i;
  };
  for (const Coupling& c : model.couplings) {
    const int follower = model.joints[c.joint].body;
    coupled[follower] = 1;
    for (int input : c.inputs) {
      const int b = model.joints[input].body;
      coupled[b] = 1;
      group[find(follower)] = find(b);
    }
  }
  std::vector<int> mechanism(n, -1);
  for (int i = 0; i < n; ++i) {
    const Body& b = model.bodies[i];
    if (coupled[i]) mechanism[i] = find(i);
    else if (b.joint < 0 && b.parent >= 0) mechanism[i] = mechanism[b.parent];
  }
  for (int i = 0; i < n; ++i)
    for (int k = i + 1; k < n; ++k)
      if (mechanism[i] >= 0 && mechanism[i] == mechanism[k]) exclude(i, k);
  return out;
}

std::vector<char> self_collision_ignored(const Model& model, const WorldOptions& options) {
  const int n = static_cast<int>(model.bodies.size());
  constexpr double kTouching = 1e-3;  // m: closer than this counts as touching
  std::vector<char> ignored = self_collision_exclusions(model, -kTouching);
  for (const auto& [a, b] : options.self_collision_ignore) {
    const int ia = model.body_index(a), ib = model.body_index(b);
    for (const auto& [name, index] : {std::pair{a, ia}, std::pair{b, ib}})
      if (index < 0) throw Error(model.source + ": self_collision_ignore: the model '" + model.name + "' has no link '" + name + "'");
    ignored[ia * n + ib] = ignored[ib * n + ia] = 1;
  }
  return ignored;
}

}  // namespace klimt::sim
