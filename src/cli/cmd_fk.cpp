// klimt fk MODEL --q ... [--frame F] [--json]
#include <cstdio>
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"

namespace klimt::cli {

void add_fk(CLI::App& app, Globals& globals, Action& action) {
  auto* sub = app.add_subcommand("fk", "Forward kinematics: world poses of links and end effectors");
  auto model = std::make_shared<std::string>();
  auto q = std::make_shared<std::string>();
  auto frame = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  sub->add_option("MODEL", *model, "Robot file (.urdf or .yaml)")->required();
  sub->add_option("--q", *q, "Independent joint values V1,V2,... in `info` order, or NAME=V,...");
  sub->add_option("--frame", *frame, "Only this link or end effector");
  sub->add_flag("--json", *json, "Print JSON");
  add_package_path(sub, globals);
  sub->callback([&globals, &action, model, q, frame, json] {
    action = [&globals, model, q, frame, json] {
      const Model m = compile(load_chain(*model, globals));
      Data d(m);
      fk(m, d, parse_q(m, *q));
      std::vector<std::pair<std::string, Eigen::Isometry3d>> out;
      if (!frame->empty()) {
        out.emplace_back(*frame, frame_pose(d, require_frame(m, *frame, *model)));
      } else {
        for (size_t i = 0; i < m.bodies.size(); ++i) out.emplace_back(m.bodies[i].name, d.X_WB[i]);
        for (size_t i = 0; i < m.frames.size(); ++i) out.emplace_back(m.frames[i].name, d.X_WF[i]);
      }
      if (*json) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& [name, X] : out) j.push_back(pose_json(name, X));
        std::cout << (frame->empty() ? j : j[0]).dump(2) << "\n";
        return 0;
      }
      std::printf("%-28s %12s %12s %12s %10s %10s %10s %10s\n", "frame", "x", "y", "z", "qw", "qx", "qy", "qz");
      for (const auto& [name, X] : out) {
        const Eigen::Quaterniond r(X.linear());
        const Eigen::Vector3d p = X.translation();
        std::printf("%-28s %12.6f %12.6f %12.6f %10.6f %10.6f %10.6f %10.6f\n", name.c_str(), p.x(), p.y(), p.z(),
                    r.w(), r.x(), r.y(), r.z());
      }
      return 0;
    };
  });
}

}  // namespace klimt::cli
