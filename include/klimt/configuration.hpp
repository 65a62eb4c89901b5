// The configuration space of a model: joint coordinates are not all a vector space. A floating
// joint's 7 coordinates are a position and a unit quaternion (w, x, y, z), its 6 velocities the
// twist in the body's own axes: [v (velocity of the body origin); w (angular velocity)], both in
// body axes, as in Pinocchio's free-flyer. Its coordinates move by the exponential map, not by
// q + v dt; every other joint's coordinate is added to.
#pragma once

#include <Eigen/Core>

#include "klimt/model.hpp"

namespace klimt {

/// q_out = q (+) v dt: scalar coordinates gain v dt; a floating joint moves along the constant
/// body twist v for dt (the exact screw motion: position and quaternion, renormalised). `q_out`
/// may be `q`. Sizes: q, q_out nq; v nv (klimt::Error otherwise). No allocation.
void integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
               double dt, Eigen::Ref<Eigen::VectorXd> q_out);

/// The velocity that carries q0 to q1 in unit time (integrate(q0, v, 1) = q1): q1 - q0 for
/// scalar coordinates, the body twist of the screw motion for a floating joint. No allocation.
void difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0, const Eigen::Ref<const Eigen::VectorXd>& q1,
                Eigen::Ref<Eigen::VectorXd> v);

/// Renormalises every floating joint's quaternion in place (sign kept); a zero or non-finite
/// quaternion becomes the identity. No allocation.
void normalize(const Model& model, Eigen::Ref<Eigen::VectorXd> q);

}  // namespace klimt
