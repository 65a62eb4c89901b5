// Test support for floating bases: klimt's own forward dynamics integrated by classical RK4 in
// the tangent space at each step's start (stage poses by integrate()), the reference the
// floating-base tests compare Bullet and the conservation laws against. Second order on the
// group (integrate() at the stage twists); the tests check that its errors fall with the step.
#pragma once

#include <Eigen/Core>

#include "klimt/configuration.hpp"
#include "klimt/dynamics.hpp"

namespace klimt::test {

inline void rk4_step(const Model& m, Data& d, Eigen::VectorXd& q, Eigen::VectorXd& v, double dt, const Eigen::Vector3d& g) {
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(m.nv);
  Eigen::VectorXd k1(m.nv), k2(m.nv), k3(m.nv), k4(m.nv), qs(m.nq);
  forward_dynamics(m, d, q, v, tau, k1, g);
  const Eigen::VectorXd v1 = v + 0.5 * dt * k1;
  integrate(m, q, v, 0.5 * dt, qs);
  forward_dynamics(m, d, qs, v1, tau, k2, g);
  const Eigen::VectorXd v2 = v + 0.5 * dt * k2;
  integrate(m, q, v1, 0.5 * dt, qs);
  forward_dynamics(m, d, qs, v2, tau, k3, g);
  const Eigen::VectorXd v3 = v + dt * k3;
  integrate(m, q, v2, dt, qs);
  forward_dynamics(m, d, qs, v3, tau, k4, g);
  const Eigen::VectorXd vbar = (v + 2 * v1 + 2 * v2 + v3) / 6;
  integrate(m, q, vbar, dt, q);
  v += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
}

}  // namespace klimt::test
