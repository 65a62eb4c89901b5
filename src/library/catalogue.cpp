// The catalogue of real robots and grippers: where it is, what it holds, and filters over the
// datasheets.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "io/number.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/library.hpp"

namespace klimt::library {
namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Edit distance, for "nearest:" in the message of an unknown name.
std::size_t distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string dir_or_default(const std::string& dir) { return dir.empty() ? catalogue_dir() : dir; }

}  // namespace

std::string catalogue_dir() {
  std::error_code ec;
  if (const char* env = std::getenv("KLIMT_LIBRARY"); env && *env) {
    if (!fs::is_directory(env, ec)) throw Error(std::string("KLIMT_LIBRARY: '") + env + "' is not a folder");
    return env;
  }
#ifdef KLIMT_INSTALLED_LIBRARY
  // An installed tree finds its catalogue from the executable's place, so that it can move.
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = (exe.parent_path() / KLIMT_INSTALLED_LIBRARY).lexically_normal();
    if (fs::is_directory(installed, ec)) return installed.string();
  }
#endif
#ifdef KLIMT_SOURCE_LIBRARY
  if (fs::is_directory(KLIMT_SOURCE_LIBRARY, ec)) return KLIMT_SOURCE_LIBRARY;
#endif
  throw Error("library: no catalogue found (set KLIMT_LIBRARY to the folder assets/library)");
}

bool is_reference(const std::string& model_path) { return model_path.rfind(kPrefix, 0) == 0; }

std::string path_of(const std::string& name_or_ref, const std::string& dir_in) {
  const std::string name = is_reference(name_or_ref) ? name_or_ref.substr(std::string(kPrefix).size()) : name_or_ref;
  const std::string dir = dir_or_default(dir_in);
  if (name.empty()) throw Error("library: a name is needed after 'library:'");
  const fs::path p = fs::path(dir) / (name + ".yaml");
  // Names are file stems only: a path ("../x") must not reach outside the catalogue.
  std::error_code ec;
  if (name.find('/') == std::string::npos && fs::is_regular_file(p, ec)) return p.string();
  std::vector<std::string> names = names_in(dir);
  std::stable_sort(names.begin(), names.end(), [&](const std::string& a, const std::string& b) {
    return distance(lower(name), lower(a)) < distance(lower(name), lower(b));
  });
  std::string nearest;
  for (std::size_t i = 0; i < std::min<std::size_t>(3, names.size()); ++i) nearest += (i ? ", " : "") + names[i];
  throw Error("library: no robot named '" + name + "'" + (nearest.empty() ? "" : " (nearest: " + nearest + ")") +
              "; `klimt library list` shows them all");
}

std::vector<Entry> list(const std::string& dir_in) {
  const std::string dir = dir_or_default(dir_in);
  std::vector<Entry> out;
  for (const std::string& name : names_in(dir)) {
    Entry e;
    e.name = name;
    e.path = (fs::path(dir) / (name + ".yaml")).string();
    const Chain chain = load_robot(e.path);
    if (!chain.datasheet) throw Error(e.path + ": a library file needs a 'datasheet:' section");
    e.datasheet = *chain.datasheet;
    const Model m = compile(chain);
    e.dof = m.nq;
    e.joints = static_cast<int>(std::count_if(m.joints.begin(), m.joints.end(),
                                              [](const JointInfo& j) { return is_scalar(j.type); }));
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<Condition> parse_filter(const std::string& filter) {
  static const std::vector<std::string> numeric = {"payload", "reach", "mass", "dof", "stroke", "force", "repeatability"};
  static const std::vector<std::string> textual = {"maker", "type"};
  std::vector<Condition> out;
  if (filter.find_first_not_of(" \t") == std::string::npos) return out;  // no filter
  std::size_t begin = 0;
  while (begin <= filter.size()) {
    const std::size_t end = std::min(filter.find(',', begin), filter.size());
    std::string item = filter.substr(begin, end - begin);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    const std::string where = "--filter: '" + item + "'";
    if (item.empty()) throw Error("--filter: an empty condition (expected QUANTITY>=VALUE, e.g. payload>=5)");
    const std::size_t op_at = item.find_first_of("<>=!");
    if (op_at == std::string::npos || op_at == 0)
      throw Error(where + ": expected QUANTITY OP VALUE with OP one of >= <= > < = != (e.g. payload>=5)");
    Condition c;
    c.quantity = lower(item.substr(0, op_at));
    c.quantity.erase(c.quantity.find_last_not_of(" \t") + 1);
    std::size_t val_at = op_at + 1;
    if (val_at < item.size() && item[val_at] == '=') ++val_at;
    c.op = item.substr(op_at, val_at - op_at);
    if (c.op == "!") throw Error(where + ": '!' alone is no operator (expected !=)");
    std::string value = item.substr(val_at);
    value.erase(0, value.find_first_not_of(" \t"));
    if (value.empty()) throw Error(where + ": no value after '" + c.op + "'");
    const bool is_num = std::find(numeric.begin(), numeric.end(), c.quantity) != numeric.end();
    const bool is_text = std::find(textual.begin(), textual.end(), c.quantity) != textual.end();
    if (!is_num && !is_text)
      throw Error(where + ": unknown quantity '" + c.quantity +
                  "' (expected payload, reach, mass, dof, stroke, force, repeatability, maker or type)");
    if (is_num) {
      const std::optional<double> v = detail::parse_number(value);
      if (!v || !std::isfinite(*v)) throw Error(where + ": '" + value + "' is not a finite number");
      c.value = *v;
    } else {
      if (c.op != "=" && c.op != "!=") throw Error(where + ": " + c.quantity + " is text and takes = or != only");
      c.text = lower(value);
    }
    out.push_back(c);
    begin = end + 1;
  }
  return out;
}

bool matches(const Entry& e, const std::vector<Condition>& conditions) {
  const Datasheet& d = e.datasheet;
  for (const Condition& c : conditions) {
    if (c.quantity == "maker" || c.quantity == "type") {
      const std::string v = lower(c.quantity == "maker" ? d.maker : d.type);
      // Text matches when it contains the value: maker=kuka finds "KUKA Deutschland GmbH".
      const bool has = v.find(c.text) != std::string::npos;
      if (has != (c.op == "=")) return false;
      continue;
    }
    std::optional<double> v;
    if (c.quantity == "payload") v = d.payload;
    else if (c.quantity == "reach") v = d.reach;
    else if (c.quantity == "mass") v = d.mass;
    else if (c.quantity == "stroke") v = d.stroke;
    else if (c.quantity == "force") v = d.grip_force_max;
    else if (c.quantity == "repeatability") v = d.repeatability;
    else if (c.quantity == "dof") v = e.dof;
    if (!v) return false;
    const double x = *v;
    const bool ok = c.op == ">=" ? x >= c.value
                    : c.op == "<=" ? x <= c.value
                    : c.op == ">"  ? x > c.value
                    : c.op == "<"  ? x < c.value
                    : c.op == "="  ? std::abs(x - c.value) <= 1e-9 * std::max(1.0, std::abs(c.value))
                                   : std::abs(x - c.value) > 1e-9 * std::max(1.0, std::abs(c.value));
    if (!ok) return false;
  }
  return true;
}

}  // namespace klimt::library
