// Collision algorithms of link pairs kept for the world's life: internal to sim::World.
#pragma once

#include <btBulletCollisionCommon.h>

#include <vector>

namespace klimt::sim::world_detail {

// Bullet makes a compound-compound collision algorithm (a hashed table of child pairs, arrays:
// heap allocations) whenever the boxes of two colliders begin to overlap and frees it when they
// part, and the algorithm itself allocates whenever two of its children part. A robot whose links
// pass close to each other, which self-collision makes pairs, allocated in the step that way (96
// times in 500 steps of the Panda's PTP). Here the pairs of two robot links get an algorithm of
// klimt's (ChildPairs: the children's convex pairs from Bullet's pools, in a table sized once),
// kept for the world's life: Bullet's pair holds a stand-in from the dispatcher's pool that
// forwards to it and, when the pair ends, gives its children's algorithms and manifolds back to
// the pools (their contacts would otherwise stay in the solver's view). Link colliders are flat
// compounds (ShapeStore::add).
// Bullet's dispatcher, whose list of contact manifolds can be given room: it grows on the heap
// each time more manifolds exist than ever before.
class Dispatcher : public btCollisionDispatcher {
 public:
  using btCollisionDispatcher::btCollisionDispatcher;
  void reserve_manifolds(int n) { m_manifoldsPtr.reserve(n); }
};

class KeptPairs {
 public:
  // `links`: the colliders whose user index 2 is `link_kind`, their user index 0..links-1.
  KeptPairs(btCollisionDispatcher& dispatcher, btCollisionConfiguration& config, int links, int link_kind);
  KeptPairs(const KeptPairs&) = delete;
  KeptPairs& operator=(const KeptPairs&) = delete;
  // Frees the kept algorithms: after the world has removed its colliders, before the dispatcher.
  ~KeptPairs();
  // Makes the algorithm of the pair (a, b) now, in that order (Bullet's, a added first), so that
  // the step does not make it when their boxes first meet.
  void keep(const btCollisionObject* a, const btCollisionObject* b);
  // The pairs of children of the kept pairs: the most manifolds they can hold at once.
  int child_pairs() const { return child_pairs_; }

 private:
  struct StandIn;
  struct ChildPairs;
  struct CreateFunc : btCollisionAlgorithmCreateFunc {
    KeptPairs* owner = nullptr;
    btCollisionAlgorithm* CreateCollisionAlgorithm(btCollisionAlgorithmConstructionInfo& ci,
                                                   const btCollisionObjectWrapper* body0,
                                                   const btCollisionObjectWrapper* body1) override;
  };
  ChildPairs*& slot(const btCollisionObject* a, const btCollisionObject* b);
  ChildPairs* make(btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* a, const btCollisionObjectWrapper* b);
  bool is_link(const btCollisionObjectWrapper* w) const;

  btCollisionDispatcher& dispatcher_;
  btCollisionAlgorithmCreateFunc* bullet_;  // Bullet's compound-compound algorithm, for the rest
  int links_, link_kind_;
  int child_pairs_ = 0;
  std::vector<ChildPairs*> kept_;  // per ordered pair of links, a * links + b
  CreateFunc create_;
};

}  // namespace klimt::sim::world_detail
