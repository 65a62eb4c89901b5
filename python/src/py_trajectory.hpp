// The Python Trajectory (shared by dynamics.cpp, which plans, and sim.cpp, which follows).
#pragma once
#include "common.hpp"
#include "klimt/trajectory.hpp"

namespace klimt::python {

/// A planned trajectory with its Model. sample() uses mutable buffers of the C++ Trajectory: the
/// mutex keeps two Python threads from sampling it at once.
struct PyTrajectory {
  PyTrajectory(ModelPtr m, Trajectory t) : model(std::move(m)), trajectory(std::move(t)) {}
  ModelPtr model;
  Trajectory trajectory;
  std::mutex mutex;
};

}  // namespace klimt::python
