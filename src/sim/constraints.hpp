// klimt's own constraint rows for Bullet multibodies, where Bullet's do not do the job:
// couplings given as expressions, and joint limits that stop a joint at the limit instead of
// after it. Internal to klimt::sim.
#pragma once

#include <BulletDynamics/Featherstone/btMultiBodyConstraint.h>

#include "klimt/model.hpp"

namespace klimt::sim {

/// Whether body 0 is a floating root: then it is the multibody's moving base, and every other
/// body's Bullet link index is one less than its body index.
inline bool has_floating_root(const Model& model) {
  return !model.bodies.empty() && model.bodies[0].joint >= 0 && model.joints[model.bodies[0].joint].type == JointType::Floating;
}
/// The Bullet link of a body: its index, one less under a floating root; -1 for that root (the base).
inline int bullet_link(const Model& model, int body) { return body - (has_floating_root(model) ? 1 : 0); }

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
  CouplingConstraint(btMultiBody* body, const Model& model, Data& data, int coupling, double erp);
  CouplingConstraint(btMultiBody* body, Model&& model, Data& data, int coupling, double erp) = delete;

  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override;

 private:
  const Model& model_;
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
