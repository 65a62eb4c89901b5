// klimt's own constraint rows for Bullet multibodies, where Bullet's do not do the job:
// couplings given as expressions, and joint limits that stop a joint at the limit instead of
// after it. Internal to klimt::sim.
#pragma once

#include <BulletDynamics/Featherstone/btMultiBodyConstraint.h>

#include <vector>

#include "klimt/model.hpp"

namespace klimt::sim {

/// Where each body of a model is in Bullet: its multibody (sim::World builds one per tree of
/// bodies under the world, or per set of trees joined by couplings) and its link there, -1 for a
/// floating root (the multibody's base).
struct BodyLinks {
  std::vector<int> tree, link;
};

/// Rows on the joints of one multibody: the Jacobian storage and the island both kinds share.
class JointSpaceConstraint : public btMultiBodyConstraint {
 public:
  JointSpaceConstraint(btMultiBody* body, int link, int rows, bool unilateral, int type);
  void finalizeMultiDof() override;
  int getIslandIdA() const override;
  int getIslandIdB() const override;
  void debugDraw(btIDebugDraw*) override {}
};

/// A dependent joint whose coupling is an expression (or has several inputs), held as one
/// bilateral row: q_dep' - sum_k (df/dx_k) x_k' = 0, with the position error q_dep - f(x)
/// corrected at the given erp. The partial derivatives are taken again every step (central
/// differences of the expression), so the row follows the curve.
class CouplingConstraint : public JointSpaceConstraint {
 public:
  /// `data` is a workspace of `model` that the constraint may overwrite while it builds its row.
  /// The dependent joint and its inputs are on `body`, the multibody of their tree (`where`).
  CouplingConstraint(btMultiBody* body, const Model& model, const BodyLinks& where, Data& data, int coupling, double erp);
  CouplingConstraint(btMultiBody* body, Model&& model, const BodyLinks& where, Data& data, int coupling, double erp) = delete;

  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override;

 private:
  const Model& model_;
  const BodyLinks& where_;
  Data& data_;
  int coupling_;
  double erp_;
};

/// Position limits of a one-degree-of-freedom joint, speculative: a row becomes active as soon
/// as the next step would cross the limit, and lets the joint arrive exactly at it. Bullet's
/// btMultiBodyJointLimitConstraint acts only once the limit is passed, so a joint driven at full
/// effort overshoots by its speed times dt and more.
class JointLimitConstraint : public JointSpaceConstraint {
 public:
  JointLimitConstraint(btMultiBody* body, int link, double lower, double upper);

  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override;

 private:
  double lower_, upper_;
};

}  // namespace klimt::sim
