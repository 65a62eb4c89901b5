// klimt from C++: load a robot, compile it, forward kinematics of its TCP, plan a small PTP
// program and simulate it with Bullet. Usage: klimt-example ROBOT.yaml|ROBOT.urdf (a fixed-base
// arm, e.g. assets/robots/industrial6.yaml).
#include <algorithm>
#include <cstdio>
#include <string>

#include <klimt/error.hpp>
#include <klimt/io.hpp>
#include <klimt/kinematics.hpp>
#include <klimt/model.hpp>
#include <klimt/sim.hpp>
#include <klimt/trajectory.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s ROBOT.yaml|ROBOT.urdf\n", argv[0]);
    return 2;
  }
  try {
    // Chain (the editable structure) -> Model (compiled, immutable) + Data (the buffers).
    const klimt::Model model = klimt::compile(klimt::load_robot(argv[1]));
    klimt::Data data(model);
    std::printf("robot %s: %d independent joints, %zu bodies\n", model.name.c_str(), model.nq, model.bodies.size());

    // The TCP: the first end effector, else the last body.
    const std::string tcp_name = model.frames.empty() ? model.bodies.back().name : model.frames.front().name;
    const klimt::FrameId tcp = klimt::require_frame(model, tcp_name);
    klimt::fk(model, data, model.q_initial);
    const Eigen::Vector3d p_start = klimt::frame_pose(data, tcp).translation();
    std::printf("fk %s at q_initial: %.4f %.4f %.4f m\n", tcp_name.c_str(), p_start.x(), p_start.y(), p_start.z());

    // A program as a file would hold it: every joint 0.3 (rad or m) further, within its limits,
    // then back to the start.
    std::string to = "[", home = "[";
    for (int j : model.independent) {
      const klimt::JointInfo& joint = model.joints[j];
      const double q0 = model.q_initial[joint.iq];
      to += std::to_string(std::clamp(q0 + 0.3, joint.lower, joint.upper)) + ",";
      home += std::to_string(q0) + ",";
    }
    to.back() = ']';
    home.back() = ']';
    const std::string program = "- ptp: {to: " + to + ", speed: 0.5}\n- ptp: {to: " + home + ", speed: 0.5}\n";
    const klimt::Trajectory trajectory =
        klimt::plan(model, klimt::read_program(program, "example program", model), model.q_initial);
    std::printf("planned %zu motions, %.3f s\n", trajectory.spans().size(), trajectory.duration());

    // Bullet follows the plan with the default computed-torque controller.
    klimt::sim::World world(model);
    world.set_state(model.q_initial, Eigen::VectorXd::Zero(model.nv));
    klimt::sim::Simulation simulation(world, klimt::sim::SimulationOptions{});
    simulation.follow(&trajectory);
    simulation.run_until(trajectory.duration());
    const klimt::sim::Summary summary = simulation.summary();
    const double max_error =
        *std::max_element(summary.max_tracking_error.begin(), summary.max_tracking_error.end());
    klimt::fk(model, data, world.q());
    const double tcp_error = (klimt::frame_pose(data, tcp).translation() - p_start).norm();
    std::printf("simulated %.3f s in %ld steps: max tracking error %.2e, tcp %.2e m from its start\n",
                summary.duration, summary.steps, max_error, tcp_error);
    return 0;
  } catch (const klimt::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
