#include "sweep/path.hpp"

#include <cctype>

#include "klimt/error.hpp"

namespace klimt::sweep {

std::string Segment::text() const {
  switch (kind) {
    case Kind::Key: return key;
    case Kind::Index: return "[" + std::to_string(index) + "]";
    case Kind::Select: return "[" + key + "=" + value + "]";
  }
  return "";
}

std::vector<Segment> parse_path(const std::string& text) {
  auto bad = [&](const std::string& why) -> Error { return Error("path '" + text + "': " + why); };
  std::vector<Segment> out;
  size_t i = 0;
  if (text.empty()) throw bad("empty");
  while (i < text.size()) {
    if (text[i] == '[') {
      const size_t close = text.find(']', i);
      if (close == std::string::npos) throw bad("'[' without ']'");
      const std::string inner = text.substr(i + 1, close - i - 1);
      Segment s;
      const size_t eq = inner.find('=');
      if (eq != std::string::npos) {
        s.kind = Segment::Kind::Select;
        s.key = inner.substr(0, eq);
        s.value = inner.substr(eq + 1);
        if (s.key.empty() || s.value.empty()) throw bad("a selector is [KEY=VALUE], e.g. [name=box]");
      } else {
        if (inner.empty() || inner.size() > 9) throw bad("an index is [N] with N = 0, 1, ...");
        for (char c : inner)
          if (!std::isdigit(static_cast<unsigned char>(c))) throw bad("'[" + inner + "]' is neither an index [N] nor a selector [KEY=VALUE]");
        s.kind = Segment::Kind::Index;
        s.index = std::stoi(inner);
      }
      out.push_back(s);
      i = close + 1;
      if (i < text.size() && text[i] != '.' && text[i] != '[') throw bad("expected '.' or '[' after ']'");
      if (i < text.size() && text[i] == '.') {
        ++i;
        if (i == text.size()) throw bad("ends with '.'");
      }
      continue;
    }
    size_t end = i;
    while (end < text.size() && text[end] != '.' && text[end] != '[' && text[end] != ']') ++end;
    if (end == i) throw bad("an empty key (two dots, or a leading dot)");
    if (end < text.size() && text[end] == ']') throw bad("']' without '['");
    out.push_back({Segment::Kind::Key, text.substr(i, end - i), "", 0});
    i = end;
    if (i < text.size() && text[i] == '.') {
      ++i;
      if (i == text.size()) throw bad("ends with '.'");
    }
  }
  return out;
}

namespace {

std::string prefix_text(const std::vector<Segment>& path, size_t n) {
  std::string s;
  for (size_t k = 0; k < n; ++k) s += (k && path[k].kind == Segment::Kind::Key ? "." : "") + path[k].text();
  return s.empty() ? "the file" : "'" + s + "'";
}

std::string keys_of(const YAML::Node& n) {
  std::string s;
  for (const auto& kv : n) s += (s.empty() ? "" : ", ") + (kv.first.IsScalar() ? kv.first.Scalar() : std::string("?"));
  return s.empty() ? "none" : s;
}

// The element of sequence n whose key equals value; -1 when none.
int select(const YAML::Node& n, const Segment& s) {
  for (size_t k = 0; k < n.size(); ++k) {
    const YAML::Node e = n[k];
    if (e.IsMap() && e[s.key] && e[s.key].IsScalar() && e[s.key].Scalar() == s.value) return static_cast<int>(k);
  }
  return -1;
}

std::string values_of(const YAML::Node& n, const std::string& key) {
  std::string s;
  for (const YAML::Node& e : n)
    if (e.IsMap() && e[key] && e[key].IsScalar()) s += (s.empty() ? "" : ", ") + e[key].Scalar();
  return s.empty() ? "none" : s;
}

}  // namespace

void set_path(YAML::Node root, const std::vector<Segment>& path, const std::string& text, const YAML::Node& value) {
  auto nothing = [&](size_t, const std::string& why) -> Error {
    return Error("path '" + text + "' matches nothing: " + why);
  };
  // yaml-cpp: assigning one Node to another rewrites the tree; reset() only rebinds the handle.
  YAML::Node cur;
  cur.reset(root);
  for (size_t k = 0; k < path.size(); ++k) {
    const Segment& s = path[k];
    const bool last = k + 1 == path.size();
    const std::string here = prefix_text(path, k);
    const YAML::Node& ccur = cur;
    if (s.kind == Segment::Kind::Key) {
      if (!cur.IsMap()) throw nothing(k, here + " is not a map, so it has no key '" + s.key + "'");
      if (last) {
        cur[s.key] = YAML::Clone(value);
        return;
      }
      if (!ccur[s.key]) throw nothing(k, here + " has no key '" + s.key + "' (its keys: " + keys_of(cur) + ")");
      YAML::Node next = ccur[s.key];
      cur.reset(next);
      continue;
    }
    if (!cur.IsSequence()) throw nothing(k, here + " is not a list, so " + s.text() + " selects nothing");
    int i = s.index;
    if (s.kind == Segment::Kind::Index) {
      if (i >= static_cast<int>(cur.size()))
        throw nothing(k, here + " has " + std::to_string(cur.size()) + " entries, so there is no " + s.text());
    } else {
      i = select(cur, s);
      if (i < 0) throw nothing(k, here + " has no entry with " + s.key + " = " + s.value + " (its " + s.key + "s: " + values_of(cur, s.key) + ")");
    }
    if (last) {
      cur[i] = YAML::Clone(value);
      return;
    }
    YAML::Node next = ccur[i];
    cur.reset(next);
  }
}

std::optional<YAML::Node> get_path(const YAML::Node& root, const std::vector<Segment>& path) {
  YAML::Node cur;
  cur.reset(root);
  for (const Segment& s : path) {
    const YAML::Node& c = cur;
    YAML::Node next;
    if (s.kind == Segment::Kind::Key) {
      if (!c.IsMap() || !c[s.key]) return std::nullopt;
      next = c[s.key];
    } else {
      if (!c.IsSequence()) return std::nullopt;
      const int i = s.kind == Segment::Kind::Index ? s.index : select(c, s);
      if (i < 0 || i >= static_cast<int>(c.size())) return std::nullopt;
      next = c[i];
    }
    cur.reset(next);
  }
  return cur;
}

const nlohmann::json* json_path(const nlohmann::json& j, const std::vector<Segment>& path) {
  const nlohmann::json* cur = &j;
  for (const Segment& s : path) {
    if (s.kind == Segment::Kind::Key) {
      if (!cur->is_object() || !cur->contains(s.key)) return nullptr;
      cur = &(*cur)[s.key];
      continue;
    }
    if (!cur->is_array()) return nullptr;
    if (s.kind == Segment::Kind::Index) {
      if (s.index >= static_cast<int>(cur->size())) return nullptr;
      cur = &(*cur)[static_cast<size_t>(s.index)];
      continue;
    }
    const nlohmann::json* found = nullptr;
    for (const nlohmann::json& e : *cur) {
      if (!e.is_object() || !e.contains(s.key)) continue;
      const nlohmann::json& v = e[s.key];
      if ((v.is_string() && v.get<std::string>() == s.value) || (!v.is_string() && v.dump() == s.value)) {
        found = &e;
        break;
      }
    }
    if (!found) return nullptr;
    cur = found;
  }
  return cur;
}

}  // namespace klimt::sweep
