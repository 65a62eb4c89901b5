// Geometric Jacobians and frame velocities.
#include "klimt/kinematics.hpp"

#include "klimt/error.hpp"
#include "model/checks.hpp"

namespace klimt {

FrameId find_frame(const Model& model, const std::string& name) {
  FrameId f;
  f.body = model.body_index(name);
  if (f.body < 0) f.frame = model.frame_index(name);
  return f;
}

const Eigen::Isometry3d& frame_pose(const Data& data, FrameId frame) {
  if (frame.body >= 0) {
    if (frame.body < static_cast<int>(data.X_WB.size())) [[likely]]
      return data.X_WB[frame.body];
  } else if (frame.frame >= 0 && frame.frame < static_cast<int>(data.X_WF.size())) [[likely]] {
    return data.X_WF[frame.frame];
  }
  detail::throw_frame("frame_pose", data, frame);
}

void jacobian_all(const Model& model, const Data& data, FrameId frame, Expressed expressed,
                  Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J) {
  detail::check_data("jacobian_all", model, data);
  detail::check_frame("jacobian_all", model, frame);
  detail::check_size("jacobian_all", "J", J.cols(), model, detail::Dim::nv_all, "columns");
  J.setZero();
  const int body = frame.body >= 0 ? frame.body : model.frames[frame.frame].body;
  const Eigen::Isometry3d& X_WF = frame_pose(data, frame);
  const Eigen::Vector3d p_WF = X_WF.translation();
  // Every joint between the frame and the world moves it.
  for (int b = body; b >= 0; b = model.bodies[b].parent) {
    const Body& bd = model.bodies[b];
    if (bd.joint < 0) continue;
    const JointInfo& j = model.joints[bd.joint];
    // A joint's motion leaves its own axis (and a revolute joint's origin) in place, so the
    // body pose after the motion gives them.
    const Eigen::Isometry3d& X_WB = data.X_WB[b];
    switch (j.type) {
      case JointType::Revolute:
      case JointType::Continuous: {
        const Eigen::Vector3d w = j.axis_index >= 0 ? Eigen::Vector3d(j.axis_sign * X_WB.linear().col(j.axis_index))
                                                    : Eigen::Vector3d(X_WB.linear() * j.axis);
        J.col(j.iv_all).head<3>() = w.cross(p_WF - X_WB.translation());
        J.col(j.iv_all).tail<3>() = w;
        break;
      }
      case JointType::Prismatic:
        J.col(j.iv_all).head<3>() = X_WB.linear() * j.axis;
        break;
      case JointType::Floating: {
        // Velocities: the body twist, linear velocity of the body origin and angular velocity,
        // in the body's own axes (configuration.hpp).
        const Eigen::Vector3d p_WB = X_WB.translation();
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d e = X_WB.linear().col(k);
          J.col(j.iv_all + k).head<3>() = e;
          J.col(j.iv_all + 3 + k).head<3>() = e.cross(p_WF - p_WB);
          J.col(j.iv_all + 3 + k).tail<3>() = e;
        }
        break;
      }
      case JointType::Fixed:
        break;
    }
  }
  if (expressed == Expressed::Local) {
    const Eigen::Matrix3d R_FW = X_WF.linear().transpose();
    for (int c = 0; c < J.cols(); ++c) {
      J.col(c).head<3>() = R_FW * J.col(c).head<3>();
      J.col(c).tail<3>() = R_FW * J.col(c).tail<3>();
    }
  }
}

void jacobian(const Model& model, Data& data, FrameId frame, Expressed expressed,
              Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J) {
  detail::check_data("jacobian", model, data);
  detail::check_frame("jacobian", model, frame);
  detail::check_size("jacobian", "J", J.cols(), model, detail::Dim::nv, "columns");
  jacobian_all(model, data, frame, expressed, data.J_all);
  if (model.couplings.empty()) {
    // Independent coordinates are all coordinates, in the same order.
    J = data.J_all;
    return;
  }
  // Chain rule: a dependent joint's column moves onto the columns of its inputs, times df/dx.
  // Dependents go in reverse evaluation order, so that a coupling of couplings passes its
  // column all the way down to independent joints.
  bool all_linear = true;
  for (const Coupling& c : model.couplings) all_linear = all_linear && c.linear;
  if (!all_linear) coupling_jacobian(model, data);  // the gradients of the expressions
  for (int ci = static_cast<int>(model.couplings.size()) - 1; ci >= 0; --ci) {
    const Coupling& c = model.couplings[ci];
    const int dep = model.joints[c.joint].iv_all;
    for (size_t k = 0; k < c.inputs.size(); ++k) {
      const double g = c.linear ? c.multiplier : data.coupling_gradient[ci][static_cast<int>(k)];
      data.J_all.col(model.joints[c.inputs[k]].iv_all) += g * data.J_all.col(dep);
    }
  }
  for (int ji : model.independent) {
    const JointInfo& j = model.joints[ji];
    J.middleCols(j.iv, j.nv) = data.J_all.middleCols(j.iv_all, j.nv);
  }
}

Eigen::Matrix<double, 6, 1> frame_velocity(const Model& model, Data& data, FrameId frame, Expressed expressed,
                                           const Eigen::Ref<const Eigen::VectorXd>& v) {
  detail::check_data("frame_velocity", model, data);
  detail::check_frame("frame_velocity", model, frame);
  detail::check_size("frame_velocity", "v", v.size(), model, detail::Dim::nv);
  jacobian_all(model, data, frame, expressed, data.J_all);
  coupling_jacobian(model, data);
  Eigen::Matrix<double, 6, 1> out = Eigen::Matrix<double, 6, 1>::Zero();
  // J_all * (dqall_dq * v), column by column, without a temporary vector.
  for (int c = 0; c < model.nv_all; ++c) {
    const double qd = data.dqall_dq.row(c).dot(v);
    if (qd != 0) out += data.J_all.col(c) * qd;
  }
  return out;
}

}  // namespace klimt
