// Metrics of a run (named ones, or any path into its report.json), the rank condition, and the
// results table: results.json and results.csv.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "klimt/error.hpp"
#include "sweep/internal.hpp"

namespace klimt::sweep::detail {

using nlohmann::json;

namespace {

json at(const json& j, std::initializer_list<const char*> keys) {
  const json* cur = &j;
  for (const char* k : keys) {
    if (!cur->is_object() || !cur->contains(k)) return nullptr;
    cur = &(*cur)[k];
  }
  return *cur;
}

json yaml_to_json(const YAML::Node& n) {
  if (n.IsSequence()) {
    json a = json::array();
    for (const YAML::Node& e : n) a.push_back(yaml_to_json(e));
    return a;
  }
  if (n.IsMap()) {
    json o = json::object();
    for (const auto& kv : n) o[kv.first.IsScalar() ? kv.first.Scalar() : "?"] = yaml_to_json(kv.second);
    return o;
  }
  if (!n.IsScalar()) return nullptr;
  const std::string& s = n.Scalar();
  if (s == "true" || s == "false") return s == "true";
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (!s.empty() && end && *end == '\0' && std::isfinite(v)) {
    // Whole numbers written as such stay whole in the results (40, not 40.0).
    if (s.find_first_not_of("+-0123456789") == std::string::npos && std::abs(v) < 9e15) return static_cast<long long>(v);
    return v;
  }
  return s;
}

// A metric's value as a number for comparisons and ranking (booleans as 0/1); nullopt for null.
std::optional<double> as_number(const json& v) {
  if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;
  if (v.is_number()) return v.get<double>();
  return std::nullopt;
}

struct Term {
  std::string metric, op;  ///< op "" (truthy), "not", or a comparison
  double value = 0;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::vector<Term> parse_condition(const std::string& text) {
  std::vector<Term> terms;
  std::vector<std::string> parts;
  size_t begin = 0;
  while (true) {
    const size_t k = text.find(" and ", begin);
    parts.push_back(trim(text.substr(begin, k == std::string::npos ? std::string::npos : k - begin)));
    if (k == std::string::npos) break;
    begin = k + 5;
  }
  for (const std::string& p : parts) {
    if (p.empty()) throw Error("'" + text + "': an empty condition around 'and'");
    Term t;
    if (p.rfind("not ", 0) == 0) {
      t.op = "not";
      t.metric = trim(p.substr(4));
    } else {
      const size_t k = p.find_first_of("<>=!");
      if (k == std::string::npos) {
        t.metric = p;
      } else {
        t.metric = trim(p.substr(0, k));
        size_t len = (k + 1 < p.size() && p[k + 1] == '=') ? 2 : 1;
        t.op = p.substr(k, len);
        if (t.op == "=" || t.op == "!") throw Error("'" + p + "': comparisons are <, <=, >, >=, == and !=");
        const std::string num = trim(p.substr(k + len));
        char* end = nullptr;
        t.value = std::strtod(num.c_str(), &end);
        if (num.empty() || !end || *end != '\0' || !std::isfinite(t.value))
          throw Error("'" + p + "': '" + num + "' is not a number");
      }
    }
    if (t.metric.empty()) throw Error("'" + p + "': names no metric");
    terms.push_back(t);
  }
  return terms;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string csv_value(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number()) {
    std::ostringstream o;
    o.precision(10);
    o << v.get<double>();
    return o.str();
  }
  return v.dump();
}

}  // namespace

json value_json(const std::string& yaml_text) {
  try {
    return yaml_to_json(YAML::Load(yaml_text));
  } catch (const YAML::Exception&) {
    return yaml_text;
  }
}

const std::vector<std::pair<std::string, std::string>>& builtin_metrics() {
  static const std::vector<std::pair<std::string, std::string>> m = {
      {"grasp_success", "every grasp held its object and put it within tolerance (report.json grasp_success)"},
      {"place_error", "m, the largest distance of an object from where it should end"},
      {"cycle_time", "s, the planned program's duration"},
      {"duration", "s, simulated (program and settling)"},
      {"max_tracking_error", "rad or m, the largest |q - q_ref| of any joint"},
      {"peak_torque_ratio", "the largest |tau| / effort limit of any joint"},
      {"torque_within_limits", "no joint's torque beyond its effort limit"},
      {"saturations", "how many times a controller saturated at an effort limit"},
      {"energy", "J, the actuators' work: the integral of sum |tau q'| over the run"},
      {"max_contact_force", "N, the largest contact normal force"},
      {"real_time_factor", "simulated seconds per wall second of the run"},
      {"wall_time", "s, the variant's process from start to end"},
  };
  return m;
}

void check_metric(const std::string& name) {
  for (const auto& [n, what] : builtin_metrics())
    if (n == name) return;
  if (name.find_first_of(".[") != std::string::npos) {
    parse_path(name);
    return;
  }
  std::string known;
  for (const auto& [n, what] : builtin_metrics()) known += (known.empty() ? "" : ", ") + n;
  throw Error("unknown metric '" + name + "' (known: " + known + "; or a path into report.json such as overall.max_torque_ratio)");
}

json metric(const std::string& name, const json& report, double wall_time) {
  if (name == "grasp_success") return at(report, {"grasp_success"});
  if (name == "place_error") {
    json worst = nullptr;
    auto take = [&](const json& list) {
      if (!list.is_array()) return;
      for (const json& e : list)
        if (e.contains("place_error") && e["place_error"].is_number())
          if (worst.is_null() || e["place_error"].get<double>() > worst.get<double>()) worst = e["place_error"];
    };
    take(at(report, {"grasps"}));
    take(at(report, {"objects"}));
    return worst;
  }
  if (name == "cycle_time") return at(report, {"program_duration"});
  if (name == "duration") return at(report, {"duration"});
  if (name == "max_tracking_error") return at(report, {"overall", "max_tracking_error"});
  if (name == "peak_torque_ratio") return at(report, {"overall", "max_torque_ratio"});
  if (name == "torque_within_limits") return at(report, {"overall", "torque_within_limits"});
  if (name == "saturations") {
    const json s = at(report, {"overall", "saturation_events"});
    return s.is_array() ? json(s.size()) : json(nullptr);
  }
  if (name == "energy") return at(report, {"energy", "actuator"});
  if (name == "max_contact_force") return at(report, {"overall", "contacts", "max_normal_force"});
  if (name == "real_time_factor") return at(report, {"real_time_factor"});
  if (name == "wall_time") return wall_time;
  const json* v = json_path(report, parse_path(name));
  return v ? *v : json(nullptr);
}

void check_condition(const std::string& condition, const std::vector<std::string>& metrics) {
  for (const Term& t : parse_condition(condition))
    if (std::find(metrics.begin(), metrics.end(), t.metric) == metrics.end())
      throw Error("'" + t.metric + "' is not one of the sweep's metrics");
}

bool satisfies(const std::string& condition, const json& metrics) {
  if (condition.empty()) return true;
  for (const Term& t : parse_condition(condition)) {
    const std::optional<double> v = metrics.contains(t.metric) ? as_number(metrics[t.metric]) : std::nullopt;
    if (!v) return false;
    bool ok = false;
    if (t.op.empty()) ok = *v != 0;
    else if (t.op == "not") ok = *v == 0;
    else if (t.op == "<") ok = *v < t.value;
    else if (t.op == "<=") ok = *v <= t.value;
    else if (t.op == ">") ok = *v > t.value;
    else if (t.op == ">=") ok = *v >= t.value;
    else if (t.op == "==") ok = *v == t.value;
    else if (t.op == "!=") ok = *v != t.value;
    if (!ok) return false;
  }
  return true;
}

json record(const Sweep& sweep, const Variant& v, const std::string& status, const std::string& error, double wall_time,
            const json& report, const std::string& digest) {
  json values = json::object();
  for (size_t a = 0; a < sweep.axes.size(); ++a) values[sweep.axes[a].label] = value_json(v.values[a]);
  json metrics = json::object();
  for (const std::string& m : sweep.metrics) metrics[m] = status == "ok" ? metric(m, report, wall_time) : json(nullptr);
  return {{"id", v.id},
          {"index", v.index},
          {"values", values},
          {"status", status},
          {"error", error.empty() ? json(nullptr) : json(error)},
          {"wall_time", wall_time},
          {"metrics", metrics},
          {"scene", "variants/" + v.id + ".yaml"},
          {"folder", status == "ok" ? json("variants/" + v.id) : json(nullptr)},
          {"digest", digest},
          {"rank", nullptr}};
}

std::pair<std::string, std::string> results_files(const Sweep& sweep, json& records, double wall_time, bool finished) {
  std::sort(records.begin(), records.end(), [](const json& a, const json& b) { return a["index"] < b["index"]; });
  // Rank: the variants that ran, satisfy the condition and have the metric, best first; ties
  // keep the order of the expansion.
  std::vector<size_t> ranked;
  for (size_t i = 0; i < records.size(); ++i) {
    json& r = records[i];
    r["rank"] = nullptr;
    if (sweep.rank.by.empty() || r["status"] != "ok" || !satisfies(sweep.rank.where, r["metrics"])) continue;
    if (!as_number(r["metrics"][sweep.rank.by])) continue;
    ranked.push_back(i);
  }
  std::stable_sort(ranked.begin(), ranked.end(), [&](size_t a, size_t b) {
    const double va = *as_number(records[a]["metrics"][sweep.rank.by]), vb = *as_number(records[b]["metrics"][sweep.rank.by]);
    return sweep.rank.descending ? va > vb : va < vb;
  });
  for (size_t k = 0; k < ranked.size(); ++k) records[ranked[k]]["rank"] = k + 1;

  int ok = 0, failed = 0;
  for (const json& r : records) (r["status"] == "ok" ? ok : failed)++;
  json axes = json::array();
  for (const Axis& a : sweep.axes) {
    json values = json::array();
    for (const std::string& v : a.values) values.push_back(value_json(v));
    axes.push_back({{"label", a.label},
                    {"robot", a.robot.empty() ? json(nullptr) : json(a.robot)},
                    {"path", a.path.empty() ? json(nullptr) : json(a.path)},
                    {"values", values}});
  }
  const char* mode = sweep.mode == Mode::Grid ? "grid" : sweep.mode == Mode::Zip ? "zip" : "random";
  json out = {{"sweep", sweep.source},
              {"name", sweep.name},
              {"scene", sweep.scene},
              {"mode", mode},
              {"axes", axes},
              {"metrics", sweep.metrics},
              {"rank", sweep.rank.by.empty() ? json(nullptr)
                                             : json{{"by", sweep.rank.by},
                                                    {"order", sweep.rank.descending ? "descending" : "ascending"},
                                                    {"where", sweep.rank.where.empty() ? json(nullptr) : json(sweep.rank.where)}}},
              {"total", sweep.variants.size()},
              {"done", records.size()},
              {"ok", ok},
              {"failed", failed},
              {"finished", finished},
              {"wall_time", wall_time},
              {"variants", records}};
  if (sweep.mode == Mode::Random) {
    out["samples"] = sweep.samples;
    out["seed"] = sweep.seed;
  }

  std::string csv = "id,status,rank";
  for (const Axis& a : sweep.axes) csv += "," + csv_field(a.label);
  for (const std::string& m : sweep.metrics) csv += "," + csv_field(m);
  csv += ",wall_time,error\n";
  for (const json& r : records) {
    csv += r["id"].get<std::string>() + "," + r["status"].get<std::string>() + "," + csv_value(r["rank"]);
    for (const Axis& a : sweep.axes) csv += "," + csv_field(csv_value(r["values"][a.label]));
    for (const std::string& m : sweep.metrics) csv += "," + csv_field(csv_value(r["metrics"][m]));
    csv += "," + csv_value(r["wall_time"]) + "," + csv_field(csv_value(r["error"])) + "\n";
  }
  return {out.dump(1) + "\n", csv};
}

}  // namespace klimt::sweep::detail
