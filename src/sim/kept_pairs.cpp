#include "sim/kept_pairs.hpp"

#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>

namespace klimt::sim::world_detail {

// Two links' compounds collided child by child, through a table of child algorithms sized once:
// each is made from the dispatcher's pool when the two children's boxes meet and given back
// when they part. (Bullet's compound-compound algorithm keeps its child pairs in a hashed table
// and a list of those to remove, which it empties with clear(): a heap allocation every time a
// pair of children parts.)
struct KeptPairs::ChildPairs : btCollisionAlgorithm {
  int na, nb;
  std::vector<btCollisionAlgorithm*> child;  // a's child i with b's child j at i * nb + j
  std::vector<btVector3> lo_b, hi_b;         // b's children's boxes, each step

  ChildPairs(const btCollisionAlgorithmConstructionInfo& ci, const btCompoundShape& a, const btCompoundShape& b)
      : btCollisionAlgorithm(ci),
        na(a.getNumChildShapes()),
        nb(b.getNumChildShapes()),
        child(static_cast<size_t>(na) * nb, nullptr),
        lo_b(nb),
        hi_b(nb) {}
  ~ChildPairs() override {
    for (btCollisionAlgorithm*& c : child) drop(c);
  }
  void drop(btCollisionAlgorithm*& c) {
    if (!c) return;
    c->~btCollisionAlgorithm();
    m_dispatcher->freeCollisionAlgorithm(c);
    c = nullptr;
  }
  void processCollision(const btCollisionObjectWrapper* body0, const btCollisionObjectWrapper* body1,
                        const btDispatcherInfo& info, btManifoldResult* result) override {
    const auto* a = static_cast<const btCompoundShape*>(body0->getCollisionShape());
    const auto* b = static_cast<const btCompoundShape*>(body1->getCollisionShape());
    const btTransform& X_a = body0->getWorldTransform();
    const btTransform& X_b = body1->getWorldTransform();
    for (int j = 0; j < nb; ++j) b->getChildShape(j)->getAabb(X_b * b->getChildTransform(j), lo_b[j], hi_b[j]);
    const btCollisionObjectWrapper* result0 = result->getBody0Wrap();
    const btCollisionObjectWrapper* result1 = result->getBody1Wrap();
    for (int i = 0; i < na; ++i) {
      const btTransform X_i = X_a * a->getChildTransform(i);
      btVector3 lo_a, hi_a;
      a->getChildShape(i)->getAabb(X_i, lo_a, hi_a);
      for (int j = 0; j < nb; ++j) {
        btCollisionAlgorithm*& c = child[static_cast<size_t>(i) * nb + j];
        if (!TestAabbAgainstAabb2(lo_a, hi_a, lo_b[j], hi_b[j])) {
          drop(c);
          continue;
        }
        const btTransform X_j = X_b * b->getChildTransform(j);
        const btCollisionObjectWrapper wi(body0, a->getChildShape(i), body0->getCollisionObject(), X_i, -1, i);
        const btCollisionObjectWrapper wj(body1, b->getChildShape(j), body1->getCollisionObject(), X_j, -1, j);
        if (!c) c = m_dispatcher->findAlgorithm(&wi, &wj, nullptr, BT_CONTACT_POINT_ALGORITHMS);
        result->setBody0Wrap(&wi);
        result->setBody1Wrap(&wj);
        result->setShapeIdentifiersA(-1, i);
        result->setShapeIdentifiersB(-1, j);
        c->processCollision(&wi, &wj, info, result);
      }
    }
    result->setBody0Wrap(result0);
    result->setBody1Wrap(result1);
  }
  btScalar calculateTimeOfImpact(btCollisionObject*, btCollisionObject*, const btDispatcherInfo&, btManifoldResult*) override {
    return 1;  // no continuous collision detection for links (the world does not ask for it)
  }
  void getAllContactManifolds(btManifoldArray& manifolds) override {
    for (btCollisionAlgorithm* c : child)
      if (c) c->getAllContactManifolds(manifolds);
  }
};

struct KeptPairs::StandIn : btCollisionAlgorithm {
  ChildPairs* kept;
  StandIn(const btCollisionAlgorithmConstructionInfo& ci, ChildPairs* k) : btCollisionAlgorithm(ci), kept(k) {}
  // The pair has ended: its children's algorithms and manifolds go back to the pools, so that no
  // contact of it stays in the solver's view.
  ~StandIn() override;
  void processCollision(const btCollisionObjectWrapper* body0, const btCollisionObjectWrapper* body1,
                        const btDispatcherInfo& info, btManifoldResult* result) override;
  btScalar calculateTimeOfImpact(btCollisionObject*, btCollisionObject*, const btDispatcherInfo&, btManifoldResult*) override {
    return 1;  // no continuous collision detection for links (the world does not ask for it)
  }
  void getAllContactManifolds(btManifoldArray& manifolds) override;
};

KeptPairs::StandIn::~StandIn() {
  for (btCollisionAlgorithm*& c : kept->child) kept->drop(c);
}
void KeptPairs::StandIn::processCollision(const btCollisionObjectWrapper* body0, const btCollisionObjectWrapper* body1,
                                          const btDispatcherInfo& info, btManifoldResult* result) {
  kept->processCollision(body0, body1, info, result);
}
void KeptPairs::StandIn::getAllContactManifolds(btManifoldArray& manifolds) { kept->getAllContactManifolds(manifolds); }

KeptPairs::KeptPairs(btCollisionDispatcher& dispatcher, btCollisionConfiguration& config, int links, int link_kind)
    : dispatcher_(dispatcher),
      bullet_(config.getCollisionAlgorithmCreateFunc(COMPOUND_SHAPE_PROXYTYPE, COMPOUND_SHAPE_PROXYTYPE)),
      links_(links),
      link_kind_(link_kind),
      kept_(static_cast<size_t>(links) * links, nullptr) {
  create_.owner = this;
  dispatcher_.registerCollisionCreateFunc(COMPOUND_SHAPE_PROXYTYPE, COMPOUND_SHAPE_PROXYTYPE, &create_);
}

KeptPairs::~KeptPairs() {
  dispatcher_.registerCollisionCreateFunc(COMPOUND_SHAPE_PROXYTYPE, COMPOUND_SHAPE_PROXYTYPE, bullet_);
  for (ChildPairs* a : kept_) {
    if (!a) continue;
    a->~ChildPairs();
    dispatcher_.freeCollisionAlgorithm(a);
  }
}

bool KeptPairs::is_link(const btCollisionObjectWrapper* w) const {
  // Only whole colliders: a compound inside a compound is Bullet's business.
  const btCollisionObject* o = w->getCollisionObject();
  return w->m_parent == nullptr && w->getCollisionShape() == o->getCollisionShape() &&
         o->getUserIndex2() == link_kind_ && o->getUserIndex() >= 0 && o->getUserIndex() < links_;
}

KeptPairs::ChildPairs*& KeptPairs::slot(const btCollisionObject* a, const btCollisionObject* b) {
  return kept_[static_cast<size_t>(a->getUserIndex()) * links_ + b->getUserIndex()];
}

void KeptPairs::keep(const btCollisionObject* a, const btCollisionObject* b) {
  ChildPairs*& kept = slot(a, b);
  if (kept) return;
  const btCollisionObjectWrapper wa(nullptr, a->getCollisionShape(), a, a->getWorldTransform(), -1, -1);
  const btCollisionObjectWrapper wb(nullptr, b->getCollisionShape(), b, b->getWorldTransform(), -1, -1);
  btCollisionAlgorithmConstructionInfo ci(&dispatcher_, -1);
  kept = make(ci, &wa, &wb);
}

KeptPairs::ChildPairs* KeptPairs::make(btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* a,
                                       const btCollisionObjectWrapper* b) {
  const auto& ca = *static_cast<const btCompoundShape*>(a->getCollisionShape());
  const auto& cb = *static_cast<const btCompoundShape*>(b->getCollisionShape());
  child_pairs_ += ca.getNumChildShapes() * cb.getNumChildShapes();
  void* memory = dispatcher_.allocateCollisionAlgorithm(sizeof(ChildPairs));
  return new (memory) ChildPairs(ci, ca, cb);
}

btCollisionAlgorithm* KeptPairs::CreateFunc::CreateCollisionAlgorithm(btCollisionAlgorithmConstructionInfo& ci,
                                                                      const btCollisionObjectWrapper* body0,
                                                                      const btCollisionObjectWrapper* body1) {
  KeptPairs& o = *owner;
  if (ci.m_manifold || !o.is_link(body0) || !o.is_link(body1)) return o.bullet_->CreateCollisionAlgorithm(ci, body0, body1);
  ChildPairs*& kept = o.slot(body0->getCollisionObject(), body1->getCollisionObject());
  if (!kept) kept = o.make(ci, body0, body1);
  void* memory = ci.m_dispatcher1->allocateCollisionAlgorithm(sizeof(StandIn));
  return new (memory) StandIn(ci, kept);
}

}  // namespace klimt::sim::world_detail
