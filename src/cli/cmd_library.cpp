// klimt library list|show|sheet: the catalogue of real robots and grippers (library.hpp).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/library.hpp"

namespace klimt::cli {
namespace {

nlohmann::json opt(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
nlohmann::json finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json entry_json(const library::Entry& e) {
  const Datasheet& d = e.datasheet;
  nlohmann::json force = nullptr;
  if (d.grip_force_max) force = {*d.grip_force_min, *d.grip_force_max};
  return {{"name", e.name},       {"maker", d.maker},    {"model", d.model},   {"kind", d.kind},
          {"type", d.type},       {"dof", e.dof},        {"joints", e.joints}, {"payload", opt(d.payload)},
          {"reach", opt(d.reach)}, {"mass", opt(d.mass)}, {"repeatability", opt(d.repeatability)},
          {"stroke", opt(d.stroke)}, {"grip_force", force}, {"sources", d.sources}, {"path", e.path}};
}

std::string num(const std::optional<double>& v, const char* fmt) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, fmt, *v);
  return buf;
}

struct ListArgs {
  Globals globals;
  std::string kind, filter;
  bool json = false;
};

int run_list(const ListArgs& a) {
  if (!a.kind.empty() && a.kind != "arm" && a.kind != "gripper")
    throw Error("--kind: '" + a.kind + "' (expected arm or gripper)");
  const std::vector<library::Condition> conditions = library::parse_filter(a.filter);
  nlohmann::json out = nlohmann::json::array();
  for (const library::Entry& e : library::list())
    if ((a.kind.empty() || e.datasheet.kind == a.kind) && library::matches(e, conditions)) out.push_back(entry_json(e));
  if (a.json) {
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::printf("%-18s %-8s %-34s %4s %8s %8s %8s\n", "name", "kind", "maker model", "dof", "payload", "reach", "mass");
  for (const nlohmann::json& e : out) {
    const std::string who = e["maker"].get<std::string>() + " " + e["model"].get<std::string>();
    auto f = [&](const char* k, const char* fmt) {
      return num(e[k].is_null() ? std::nullopt : std::optional<double>(e[k].get<double>()), fmt);
    };
    std::printf("%-18s %-8s %-34s %4d %8s %8s %8s\n", e["name"].get<std::string>().c_str(),
                e["kind"].get<std::string>().c_str(), who.c_str(), e["dof"].get<int>(), f("payload", "%.1f kg").c_str(),
                f("reach", "%.3f m").c_str(), f("mass", "%.1f kg").c_str());
  }
  std::printf("%zu of the catalogue (%s)\n", out.size(), library::catalogue_dir().c_str());
  return 0;
}

struct ShowArgs {
  Globals globals;
  std::string name, render, plot;
  bool json = false, workspace = false;
  int samples = 20000;
};

int run_show(const ShowArgs& a) {
  const std::string path = library::path_of(a.name);
  const std::string stem = std::filesystem::path(path).stem().string();
  library::Entry entry;
  for (library::Entry& e : library::list())
    if (e.name == stem) entry = std::move(e);
  const Model m = compile(load_chain(path, a.globals));
  nlohmann::json j = entry_json(entry);
  j["notes"] = entry.datasheet.notes;
  nlohmann::json joints = nlohmann::json::array();
  for (const JointInfo& ji : m.joints) {
    if (!is_scalar(ji.type)) continue;
    nlohmann::json on = nlohmann::json::array();
    if (ji.coupling >= 0)
      for (int in : m.couplings[ji.coupling].inputs) on.push_back(m.joints[in].name);
    joints.push_back({{"name", ji.name}, {"type", to_string(ji.type)}, {"lower", finite(ji.lower)},
                      {"upper", finite(ji.upper)}, {"velocity", finite(ji.velocity)},
                      {"acceleration", finite(ji.acceleration)}, {"effort", finite(ji.effort)},
                      {"depends_on", on}});
  }
  j["limits"] = joints;
  if (!a.render.empty()) {
    library::write_picture(m, a.render);
    j["picture"] = a.render;
  }
  if (a.workspace) {
    if (a.samples < 100) throw Error("--samples: " + std::to_string(a.samples) + " (expected 100 or more)");
    const library::Workspace w = library::sample_workspace(m, entry.datasheet, a.samples);
    const std::string plot = a.plot.empty() ? stem + "_workspace.png" : a.plot;
    library::write_workspace_plot(w, entry.datasheet.reach, entry.datasheet.maker + " " + entry.datasheet.model +
                                                               ": workspace side view", plot);
    nlohmann::json ws = {{"samples", a.samples}, {"point", w.point}, {"from", w.from}, {"reach", w.reach},
                         {"z_min", w.z_min}, {"z_max", w.z_max}, {"plot", plot}};
    if (entry.datasheet.reach) ws["deviation"] = (w.reach - *entry.datasheet.reach) / *entry.datasheet.reach;
    j["workspace"] = ws;
  }
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  const Datasheet& d = entry.datasheet;
  std::cout << d.maker << " " << d.model << " (" << entry.name << ", " << d.kind << (d.type.empty() ? "" : ", " + d.type)
            << ")\n";
  std::cout << "dof " << entry.dof << " (" << entry.joints << " joints), payload " << num(d.payload, "%.2f kg") << ", reach "
            << num(d.reach, "%.3f m") << ", mass " << num(d.mass, "%.2f kg");
  if (d.repeatability) std::cout << ", repeatability " << num(d.repeatability, "%.5f m");
  if (d.stroke) std::cout << ", stroke " << num(d.stroke, "%.3f m");
  if (d.grip_force_max)
    std::cout << ", grip force " << num(d.grip_force_min, "%.0f") << "-" << num(d.grip_force_max, "%.0f N");
  std::cout << "\nlimits (rad, m, rad/s, m/s, N m, N):\n";
  for (const nlohmann::json& l : joints) {
    auto f = [&](const char* k) { return l[k].is_null() ? std::string("-") : num(l[k].get<double>(), "%.4g"); };
    std::cout << "  " << l["name"].get<std::string>() << "  " << l["type"].get<std::string>() << "  [" << f("lower")
              << ", " << f("upper") << "]  velocity " << f("velocity") << "  effort " << f("effort");
    if (!l["depends_on"].empty()) std::cout << "  (follows " << l["depends_on"][0].get<std::string>() << ")";
    std::cout << "\n";
  }
  std::cout << "sources:\n";
  for (const std::string& s : d.sources) std::cout << "  " << s << "\n";
  if (!d.notes.empty()) std::cout << "notes: " << d.notes << "\n";
  if (j.contains("picture")) std::cout << "picture: " << a.render << "\n";
  if (j.contains("workspace")) {
    const nlohmann::json& w = j["workspace"];
    std::cout << "workspace: " << w["point"].get<std::string>() << " from " << w["from"].get<std::string>()
              << ", sampled reach " << num(w["reach"].get<double>(), "%.4f m");
    if (w.contains("deviation")) std::cout << " (" << num(100 * w["deviation"].get<double>(), "%+.2f") << " % of the datasheet's)";
    std::cout << ", plot " << w["plot"].get<std::string>() << "\n";
  }
  return 0;
}

struct SheetArgs {
  Globals globals;
  std::string out, kind;
  int columns = 8, tile = 240;
};

int run_sheet(const SheetArgs& a) {
  if (!a.kind.empty() && a.kind != "arm" && a.kind != "gripper")
    throw Error("--kind: '" + a.kind + "' (expected arm or gripper)");
  std::vector<library::Entry> entries;
  for (library::Entry& e : library::list())
    if (a.kind.empty() || e.datasheet.kind == a.kind) entries.push_back(std::move(e));
  library::write_contact_sheet(entries, a.out, a.columns, a.tile);
  std::cout << a.out << ": " << entries.size() << " entries\n";
  return 0;
}

}  // namespace

void add_library(CLI::App& app, Action& action) {
  auto* lib = app.add_subcommand("library", "The catalogue of real robots and grippers (library:NAME as a model)");
  lib->require_subcommand(1);

  auto* list = lib->add_subcommand("list", "List the catalogue");
  auto la = std::make_shared<ListArgs>();
  list->add_option("--kind", la->kind, "arm or gripper");
  list->add_option("--filter", la->filter, "Conditions such as payload>=5,reach>=0.9 (payload, reach, mass, dof, stroke, "
                                           "force, repeatability; maker=, type=)");
  list->add_flag("--json", la->json, "Print JSON");
  bind_run(list, action, la, run_list);

  auto* show = lib->add_subcommand("show", "The data sheet of one entry");
  auto sa = std::make_shared<ShowArgs>();
  show->add_option("NAME", sa->name, "Catalogue name (see klimt library list)")->required();
  show->add_flag("--json", sa->json, "Print JSON");
  show->add_option("--render", sa->render, "Write a picture of it (PNG)");
  show->add_flag("--workspace", sa->workspace, "Sample the workspace, report the reach, write a side-view plot");
  show->add_option("--plot", sa->plot, "The workspace plot's file (default NAME_workspace.png)");
  show->add_option("--samples", sa->samples, "Workspace samples (default 20000)");
  bind_run(show, action, sa, run_show);

  auto* sheet = lib->add_subcommand("sheet", "A contact sheet of the catalogue (PNG)");
  auto sh = std::make_shared<SheetArgs>();
  sheet->add_option("-o,--output", sh->out, "PNG file")->required();
  sheet->add_option("--kind", sh->kind, "arm or gripper");
  sheet->add_option("--columns", sh->columns, "Tiles per row (default 8)");
  sheet->add_option("--tile", sh->tile, "Tile size in pixels (default 240)");
  bind_run(sheet, action, sh, run_sheet);
}

}  // namespace klimt::cli
