// Forward kinematics over Model/Data.
//
// Every function checks its arguments against the model first (integer compares, no
// allocation): a vector or matrix of the wrong size, a FrameId that names no link or end
// effector of the model, an index out of range or a Data made for another model throws
// klimt::Error naming the function, the argument and both sizes, e.g.
// `fk: q has 6 entries, the model 'panda' has nq = 8`.
#pragma once

#include <Eigen/Core>
#include <string>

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

/// A frame of the model: a body (link) or an end effector.
struct FrameId {
  int body = -1;   ///< body index, when this names a link
  int frame = -1;  ///< end-effector index, when this names an end effector
  bool valid() const { return body >= 0 || frame >= 0; }
};

/// Looks up a link or end-effector name; invalid FrameId when there is none.
FrameId find_frame(const Model& model, const std::string& name);

/// The same, throwing klimt::Error "CONTEXT: no link or end effector named 'X' (nearest: ...)"
/// when there is none; CONTEXT defaults to the model's source file (or its name).
FrameId require_frame(const Model& model, const std::string& name, const std::string& context = {});

/// World pose of a frame after fk(). Throws klimt::Error for an invalid FrameId (or one out of
/// the range of `data`).
const Eigen::Isometry3d& frame_pose(const Data& data, FrameId frame);

enum class Expressed {
  World,  ///< rows in world axes
  Local,  ///< rows in the frame's own axes
};

/// Geometric Jacobian of `frame` with respect to the independent velocities (6 x model.nv):
/// rows 0-2 the linear velocity of the frame's origin, rows 3-5 its angular velocity, in world
/// or local axes. Dependent joints enter through the chain rule (exact for linear couplings,
/// central differences of the expression otherwise). Call fk() first. No allocation.
void jacobian(const Model& model, Data& data, FrameId frame, Expressed expressed,
              Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J);

/// The same with respect to all joint velocities (6 x model.nv_all), dependent joints as
/// separate columns. Call fk() first. No allocation.
void jacobian_all(const Model& model, const Data& data, FrameId frame, Expressed expressed,
                  Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J);

/// Spatial velocity [v; w] of `frame` for independent velocities `v` (after fk()): J v.
/// No allocation.
Eigen::Matrix<double, 6, 1> frame_velocity(const Model& model, Data& data, FrameId frame, Expressed expressed,
                                           const Eigen::Ref<const Eigen::VectorXd>& v);

/// Residuals of the loop closures at the current data.X_WB: position error (m) per closure and,
/// for fixed closures, the orientation error angle (rad) added to it.
double loop_closure_residual(const Model& model, const Data& data, int closure);

}  // namespace klimt
