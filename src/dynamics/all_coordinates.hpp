// Inverse dynamics in all coordinates (dependent joints as coordinates of their own), for the
// simulator: internal to klimt.
#pragma once

#include <Eigen/Core>

#include "klimt/model.hpp"

namespace klimt::detail {

/// The joint forces of every coordinate, M_all a_all + h_all, into data.tau_all (size nv_all),
/// at the configuration of the independent coordinates q (dependent ones from their couplings)
/// with velocities v_all and accelerations a_all of every coordinate: the rigid bodies alone (no
/// joint damping, friction or armature: the simulator applies those itself). Unlike rnea() the
/// dependent coordinates' motion is not derived from q's: they may be what a simulator
/// measured. Sizes are the caller's to get right (no checks: a hot path of sim::World). No
/// allocation. Not for floating joints.
void rnea_all(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
              const Eigen::Ref<const Eigen::VectorXd>& v_all, const Eigen::Ref<const Eigen::VectorXd>& a_all,
              const Eigen::Vector3d& gravity);

/// G' S G into out (nv x nv), for the coupling Jacobian G = d q_all / d q (nv_all x nv) and a
/// symmetric S (nv_all x nv_all), with work (nv x nv_all) as workspace. G is the identity but
/// for the dependent joints' rows, a coefficient or two each: its zeros are skipped, which makes
/// the cost that of its nonzeros (a dense product of a cell of two Pandas, 18 coordinates, cost
/// ten times one Panda's). No allocation.
void congruence(const Eigen::MatrixXd& G, const Eigen::MatrixXd& S, Eigen::MatrixXd& work, Eigen::Ref<Eigen::MatrixXd> out);

/// out += c G' diag(w) G, G's zeros skipped as in congruence(). No allocation.
void add_weighted_gram(const Eigen::MatrixXd& G, const Eigen::VectorXd& w, double c, Eigen::Ref<Eigen::MatrixXd> out);

}  // namespace klimt::detail
