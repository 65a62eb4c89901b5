// klimt info MODEL [--json]
#include <iostream>

#include "cli/common.hpp"

namespace klimt::cli {
namespace {

nlohmann::json info_json(const Chain& chain, const Model& m) {
  nlohmann::json joints = nlohmann::json::array();
  for (const JointInfo& j : m.joints) {
    nlohmann::json on = nlohmann::json::array();
    if (j.coupling >= 0)
      for (int in : m.couplings[j.coupling].inputs) on.push_back(m.joints[in].name);
    joints.push_back({{"name", j.name}, {"type", to_string(j.type)}, {"dependent", j.coupling >= 0},
                      {"depends_on", on}});
  }
  nlohmann::json bases = nlohmann::json::array();
  for (const Base& b : chain.bases) bases.push_back(b.name);
  nlohmann::json ees = nlohmann::json::array();
  for (const EndEffector& e : chain.end_effectors) ees.push_back({{"name", e.name}, {"kind", to_string(e.kind)}});
  nlohmann::json chains = nlohmann::json::array();
  for (const OpenChain& oc : m.open_chains) chains.push_back({{"link", oc.link}, {"path", oc.path}});
  const Classification& c = m.classification;
  return {{"name", m.name},
          {"dof", m.nv},
          {"joints", joints},
          {"links", chain.links.size()},
          {"bases", bases},
          {"end_effectors", ees},
          {"class", {{"true", c.is_true}, {"connected", c.connected}, {"simple", c.simple}, {"open", c.open},
                     {"closed", c.closed}, {"partly_closed", c.partly_closed}}},
          {"open_chains", chains},
          {"loop_closures", m.closures.size()}};
}

void print_text(const nlohmann::json& j) {
  std::cout << "name: " << j["name"].get<std::string>() << "\n"
            << "dof (independent joints): " << j["dof"] << "\n"
            << "links: " << j["links"] << ", loop closures: " << j["loop_closures"] << "\n";
  std::cout << "bases:";
  for (const auto& b : j["bases"]) std::cout << ' ' << b.get<std::string>();
  std::cout << "\nend effectors:";
  for (const auto& e : j["end_effectors"])
    std::cout << ' ' << e["name"].get<std::string>() << " (" << e["kind"].get<std::string>() << ")";
  std::cout << "\njoints:\n";
  for (const auto& jt : j["joints"]) {
    std::cout << "  " << jt["name"].get<std::string>() << "  " << jt["type"].get<std::string>();
    if (jt["dependent"].get<bool>()) {
      std::cout << "  depends on";
      for (const auto& d : jt["depends_on"]) std::cout << ' ' << d.get<std::string>();
    }
    std::cout << "\n";
  }
  std::cout << "class:";
  for (const char* k : {"true", "connected", "simple", "open", "closed", "partly_closed"})
    std::cout << ' ' << k << '=' << (j["class"][k].get<bool>() ? "yes" : "no");
  std::cout << "\nopen chains (theorem 4):\n";
  for (const auto& oc : j["open_chains"]) {
    // The path starts at a base, which is named after the element it carries.
    std::cout << "  " << oc["link"].get<std::string>() << ": base(" << oc["path"][0].get<std::string>() << ")";
    for (size_t i = 1; i < oc["path"].size(); ++i) std::cout << " -> " << oc["path"][i].get<std::string>();
    std::cout << "\n";
  }
}

struct InfoArgs {
  Globals globals;
  std::string model;
  bool json = false;
};

int run_info(const InfoArgs& a) {
  const Chain chain = load_chain(a.model, a.globals);
  const Model m = compile(chain);
  const nlohmann::json j = info_json(chain, m);
  if (a.json) std::cout << j.dump(2) << "\n";
  else print_text(j);
  return 0;
}

}  // namespace

void add_info(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("info", "Describe a robot: joints, bases, end effectors, chain class");
  auto a = std::make_shared<InfoArgs>();
  sub->add_option("MODEL", a->model, "Robot file (.urdf or .yaml)")->required();
  sub->add_flag("--json", a->json, "Print JSON");
  bind_run(sub, action, a, run_info);
}

}  // namespace klimt::cli
