#include "sim/constraints.hpp"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <cmath>

namespace klimt::sim {

JointSpaceConstraint::JointSpaceConstraint(btMultiBody* body, int link, int rows, bool unilateral, int type)
    : btMultiBodyConstraint(body, body, link, link, rows, unilateral, type) {}

void JointSpaceConstraint::finalizeMultiDof() {
  allocateJacobiansMultiDof();
  m_numDofsFinalized = m_jacSizeBoth;
}

// Every row acts inside one multibody: its island is the link's.
int JointSpaceConstraint::getIslandIdA() const {
  const btMultiBodyLinkCollider* c = m_bodyA->getLink(m_linkA).m_collider;
  return c ? c->getIslandTag() : -1;
}
int JointSpaceConstraint::getIslandIdB() const { return getIslandIdA(); }

CouplingConstraint::CouplingConstraint(btMultiBody* body, const Model& model, const BodyLinks& where, Data& data,
                                       int coupling, double erp)
    : JointSpaceConstraint(body, where.link[model.joints[model.couplings[coupling].joint].body], /*rows=*/1,
                           /*unilateral=*/false, MAX_MULTIBODY_CONSTRAINT_TYPE),
      model_(model),
      where_(where),
      data_(data),
      coupling_(coupling),
      erp_(erp) {}

void CouplingConstraint::createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                                              const btContactSolverInfo& info) {
  if (m_numDofsFinalized != m_jacSizeBoth) finalizeMultiDof();
  const Coupling& c = model_.couplings[coupling_];
  // The joint values of this multibody as Bullet has them now (a coupling's joints are all in
  // one, and a floating root is never its input).
  const int tree = where_.tree[model_.joints[c.joint].body];
  for (const JointInfo& j : model_.joints)
    if (j.nq == 1 && where_.tree[j.body] == tree) data_.q_all[j.iq_all] = m_bodyA->getJointPos(where_.link[j.body]);
  const double f = evaluate_coupling(model_, data_, coupling_);
  btScalar* jac = jacobianA(0);
  for (int k = 0; k < m_jacSizeA; ++k) jac[k] = 0;
  // Bullet's Jacobian columns: 6 for the base, then each link's degrees of freedom.
  const auto column = [&](int joint) { return 6 + m_bodyA->getLink(where_.link[model_.joints[joint].body]).m_dofOffset; };
  jac[column(c.joint)] = 1;
  for (int input : c.inputs) {
    const int iq = model_.joints[input].iq_all;
    const double x = data_.q_all[iq], h = 1e-6 * std::max(1.0, std::abs(x));
    data_.q_all[iq] = x + h;
    const double fp = evaluate_coupling(model_, data_, coupling_);
    data_.q_all[iq] = x - h;
    const double fm = evaluate_coupling(model_, data_, coupling_);
    data_.q_all[iq] = x;
    jac[column(input)] -= (fp - fm) / (2 * h);
  }
  btScalar* jac_b = jacobianB(0);
  for (int k = 0; k < m_jacSizeBoth - m_jacSizeA; ++k) jac_b[k] = 0;

  const double error = data_.q_all[model_.joints[c.joint].iq_all] - f;
  btMultiBodySolverConstraint& row = rows.expandNonInitializing();
  const btVector3 zero(0, 0, 0);
  fillMultiBodyConstraint(row, data, jacobianA(0), jacobianB(0), zero, zero, zero, zero, erp_ * error, info,
                          -m_maxAppliedImpulse, m_maxAppliedImpulse);
  row.m_orgConstraint = this;
  row.m_orgDofIndex = 0;
}

JointLimitConstraint::JointLimitConstraint(btMultiBody* body, int link, double lower, double upper)
    : JointSpaceConstraint(body, link, /*rows=*/2, /*unilateral=*/true, MULTIBODY_CONSTRAINT_LIMIT),
      lower_(lower),
      upper_(upper) {}

void JointLimitConstraint::createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                                                const btContactSolverInfo& info) {
  if (m_numDofsFinalized != m_jacSizeBoth) finalizeMultiDof();
  const double q = m_bodyA->getJointPos(m_linkA), v = m_bodyA->getJointVel(m_linkA), dt = info.m_timeStep;
  const int column = 6 + m_bodyA->getLink(m_linkA).m_dofOffset;
  const btVector3 zero(0, 0, 0);
  for (int row = 0; row < 2; ++row) {
    // s >= 0 is the distance to the limit; s' = sign * q'.
    const double sign = row == 0 ? 1.0 : -1.0;
    const double s = row == 0 ? q - lower_ : upper_ - q;
    // Active when this step's velocity would reach the limit (with a margin for the velocity the
    // forces of this step add).
    if (s > std::abs(v) * dt * 2 + 1e-4) continue;
    btScalar* jac = jacobianA(row);
    for (int k = 0; k < m_jacSizeA; ++k) jac[k] = 0;
    jac[column] = sign;
    btScalar* jac_b = jacobianB(row);
    for (int k = 0; k < m_jacSizeBoth - m_jacSizeA; ++k) jac_b[k] = 0;
    // Arrive at the limit within the step (s' >= -s/dt); once past it, return at 20% a step.
    const double desired = s >= 0 ? -s / dt : -0.2 * s / dt;
    btMultiBodySolverConstraint& constraint = rows.expandNonInitializing();
    fillMultiBodyConstraint(constraint, data, jacobianA(row), jacobianB(row), zero, zero, zero, zero, 0, info, 0,
                            m_maxAppliedImpulse, false, 1, false, desired);
    constraint.m_orgConstraint = this;
    constraint.m_orgDofIndex = row;
  }
}

}  // namespace klimt::sim
