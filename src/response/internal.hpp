// What the files of src/response share (not part of the public API).
#pragma once

#include <string>

#include "klimt/kinematics.hpp"
#include "klimt/response.hpp"

namespace klimt::response::detail {

/// Where the loop is excited and measured, resolved against the model.
struct Target {
  int iv = -1;          ///< the joint's independent coordinate (joint excitations)
  int joint = -1;       ///< its index in model.joints
  FrameId frame;        ///< the TCP (TCP excitations; and the frame of the residual vibration)
  std::string frame_name;
  int row = -1;         ///< 0..5: the row of the TCP's Jacobian (linear x y z, angular x y z)
  bool tcp = false;
};

/// Resolves options.joint or options.tcp + direction; the frame of the residual vibration is the
/// TCP, else the model's first end effector, else the (last) body with the most moving joints
/// above it. Throws klimt::Error naming the
/// option for an unknown or dependent joint, an unknown frame, both or neither given.
Target resolve_target(const Model& model, const Options& options);

/// The controller of the loop as sim::Simulation runs it: kind, default gains at q0, the
/// options' per-joint gains.
sim::ControllerOptions controller_options(const Model& model, const Options& options, const Eigen::VectorXd& q0);

/// options.q0, or the model's initial values; checked for its size.
Eigen::VectorXd operating_point(const Model& model, const Options& options);

/// "MODEL: " for messages.
std::string context(const Model& model, const Options& options);

}  // namespace klimt::response::detail
