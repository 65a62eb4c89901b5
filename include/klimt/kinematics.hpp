// Forward kinematics over Model/Data.
#pragma once

#include <Eigen/Core>

#include "klimt/model.hpp"

namespace klimt {

/// Fills data.q_all from the independent coordinates q (size model.nq): independent joints are
/// copied, dependent joints evaluated in dependency order. No allocation.
void expand_dependent(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q);

/// Fills data.dqall_dq (d q_all / d q) at data.q_all: exact for linear couplings, central
/// differences for expressions. No allocation.
void coupling_jacobian(const Model& model, Data& data);

/// Forward kinematics: world pose of every body (data.X_WB) and end effector (data.X_WF) from
/// the independent coordinates q. Dependent joints are expanded first. No allocation.
void fk(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q);

/// The same, from all coordinates as they stand in data.q_all (dependent joints not touched).
void fk_from_all(const Model& model, Data& data);

/// The motion of a joint for coordinates q (nq entries at q[0]): joint frame -> body frame.
Eigen::Isometry3d joint_motion(const JointInfo& joint, const double* q);

/// Residuals of the loop closures at the current data.X_WB: position error (m) per closure and,
/// for fixed closures, the orientation error angle (rad) added to it.
double loop_closure_residual(const Model& model, const Data& data, int closure);

}  // namespace klimt
