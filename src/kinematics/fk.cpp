// Forward kinematics: body and end-effector poses from joint coordinates.
#include "klimt/kinematics.hpp"

namespace klimt {

Eigen::Isometry3d joint_motion(const JointInfo& joint, const double* q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  switch (joint.type) {
    case JointType::Revolute:
    case JointType::Continuous:
      X.linear() = Eigen::AngleAxisd(q[0], joint.axis).toRotationMatrix();
      break;
    case JointType::Prismatic:
      X.translation() = joint.axis * q[0];
      break;
    case JointType::Floating:
      X.translation() = Eigen::Vector3d(q[0], q[1], q[2]);
      X.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
      break;
    case JointType::Fixed:
      break;
  }
  return X;
}

void fk_from_all(const Model& model, Data& data) {
  const int n = static_cast<int>(model.bodies.size());
  for (int i = 0; i < n; ++i) {
    const Body& b = model.bodies[i];
    Eigen::Isometry3d X = b.parent < 0 ? b.X_PJ : data.X_WB[b.parent] * b.X_PJ;
    if (b.joint >= 0) {
      const JointInfo& j = model.joints[b.joint];
      X = X * joint_motion(j, data.q_all.data() + j.iq_all);
    }
    data.X_WB[i] = X;
  }
  for (size_t f = 0; f < model.frames.size(); ++f) {
    const FrameInfo& fr = model.frames[f];
    data.X_WF[f] = fr.body < 0 ? fr.X_BF : data.X_WB[fr.body] * fr.X_BF;
  }
}

void fk(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  expand_dependent(model, data, q);
  fk_from_all(model, data);
}

double loop_closure_residual(const Model& model, const Data& data, int closure) {
  const LoopClosure& c = model.closures[closure];
  const Eigen::Isometry3d X_WA = c.body_a < 0 ? c.X_AF : data.X_WB[c.body_a] * c.X_AF;
  // The joint frame of body b: where its own joint sits.
  const Body& b = model.bodies[c.body_b];
  const Eigen::Isometry3d X_WJ = b.parent < 0 ? b.X_PJ : data.X_WB[b.parent] * b.X_PJ;
  double r = (X_WA.translation() - X_WJ.translation()).norm();
  if (c.fixed) r += Eigen::AngleAxisd(X_WA.linear().transpose() * X_WJ.linear()).angle();
  return r;
}

}  // namespace klimt
