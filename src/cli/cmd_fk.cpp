// klimt fk MODEL --q ... [--frame F] [--json]
#include <cstdio>
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"

namespace klimt::cli {
namespace {

struct FkArgs {
  Globals globals;
  std::string model, q, frame;
  bool json = false;
};

int run_fk(const FkArgs& a) {
  const Model m = compile(load_chain(a.model, a.globals));
  Data d(m);
  fk(m, d, parse_q(m, a.q));
  std::vector<std::pair<std::string, Eigen::Isometry3d>> out;
  if (!a.frame.empty()) {
    out.emplace_back(a.frame, frame_pose(d, require_frame(m, a.frame, a.model)));
  } else {
    for (size_t i = 0; i < m.bodies.size(); ++i) out.emplace_back(m.bodies[i].name, d.X_WB[i]);
    for (size_t i = 0; i < m.frames.size(); ++i) out.emplace_back(m.frames[i].name, d.X_WF[i]);
  }
  if (a.json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& [name, X] : out) j.push_back(pose_json(name, X));
    std::cout << (a.frame.empty() ? j : j[0]).dump(2) << "\n";
    return 0;
  }
  std::printf("%-28s %12s %12s %12s %10s %10s %10s %10s\n", "frame", "x", "y", "z", "qw", "qx", "qy", "qz");
  for (const auto& [name, X] : out) {
    const Eigen::Quaterniond r(X.linear());
    const Eigen::Vector3d p = X.translation();
    std::printf("%-28s %12.6f %12.6f %12.6f %10.6f %10.6f %10.6f %10.6f\n", name.c_str(), p.x(), p.y(), p.z(), r.w(),
                r.x(), r.y(), r.z());
  }
  return 0;
}

}  // namespace

void add_fk(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("fk", "Forward kinematics: world poses of links and end effectors");
  auto a = std::make_shared<FkArgs>();
  sub->add_option("MODEL", a->model, "Robot file (.urdf or .yaml)")->required();
  sub->add_option("--q", a->q, "Independent joint values V1,V2,... in `info` order, or NAME=V,...");
  sub->add_option("--frame", a->frame, "Only this link or end effector");
  sub->add_flag("--json", a->json, "Print JSON");
  bind_run(sub, action, a, run_fk);
}

}  // namespace klimt::cli
