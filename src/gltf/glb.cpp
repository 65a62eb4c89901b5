// The glTF 2.0 binary writer (see glb.hpp): the buffer is laid out accessor by accessor, each
// in its own 4-byte-aligned buffer view, then the JSON is written and both are framed as chunks.
#include "gltf/glb.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "klimt/error.hpp"
#include "klimt/io.hpp"

namespace klimt::gltf {

using nlohmann::json;

namespace {

constexpr int kFloat = 5126, kUnsignedByte = 5121, kUnsignedShort = 5123, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// The binary chunk and the accessors that point into it.
class Builder {
 public:
  explicit Builder(json& gltf) : gltf_(gltf) {
    gltf_["bufferViews"] = json::array();
    gltf_["accessors"] = json::array();
  }

  // Float vectors of `width` components (VEC3, VEC4, SCALAR), min and max per component.
  int floats(const std::vector<float>& v, int width, int target) {
    std::vector<double> lo(width, std::numeric_limits<double>::infinity()), hi(width, -std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < v.size(); ++i) {
      lo[i % width] = std::min<double>(lo[i % width], v[i]);
      hi[i % width] = std::max<double>(hi[i % width], v[i]);
    }
    return accessor(v.data(), v.size() * sizeof(float), kFloat, v.size() / width, type(width), lo, hi, target, false);
  }

  int colors(const std::vector<std::uint8_t>& v) {
    std::vector<double> lo(4, 255), hi(4, 0);
    for (size_t i = 0; i < v.size(); ++i) {
      lo[i % 4] = std::min<double>(lo[i % 4], v[i]);
      hi[i % 4] = std::max<double>(hi[i % 4], v[i]);
    }
    // min and max of a normalized accessor are in its stored values' unit (0..255 for bytes).
    return accessor(v.data(), v.size(), kUnsignedByte, v.size() / 4, "VEC4", lo, hi, kArrayBuffer, true);
  }

  int indices(const std::vector<std::uint32_t>& v, size_t vertices) {
    const std::uint32_t lo = v.empty() ? 0 : *std::min_element(v.begin(), v.end());
    const std::uint32_t hi = v.empty() ? 0 : *std::max_element(v.begin(), v.end());
    if (vertices <= 65535) {
      std::vector<std::uint16_t> s(v.begin(), v.end());
      return accessor(s.data(), s.size() * 2, kUnsignedShort, s.size(), "SCALAR", {double(lo)}, {double(hi)}, kElementArrayBuffer, false);
    }
    return accessor(v.data(), v.size() * 4, kUnsignedInt, v.size(), "SCALAR", {double(lo)}, {double(hi)}, kElementArrayBuffer, false);
  }

  std::string& bin() { return bin_; }

 private:
  static const char* type(int width) { return width == 1 ? "SCALAR" : width == 3 ? "VEC3" : "VEC4"; }

  int accessor(const void* data, size_t bytes, int component, size_t count, const char* type, const std::vector<double>& lo,
               const std::vector<double>& hi, int target, bool normalized) {
    while (bin_.size() % 4) bin_.push_back('\0');
    json view = {{"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", bytes}};
    if (target) view["target"] = target;
    bin_.append(static_cast<const char*>(data), bytes);
    gltf_["bufferViews"].push_back(view);
    json a = {{"bufferView", gltf_["bufferViews"].size() - 1}, {"componentType", component}, {"count", count}, {"type", type},
              {"min", lo}, {"max", hi}};
    if (normalized) a["normalized"] = true;
    gltf_["accessors"].push_back(a);
    return static_cast<int>(gltf_["accessors"].size()) - 1;
  }

  json& gltf_;
  std::string bin_;
};

void check(bool ok, const std::string& what) {
  if (!ok) throw Error("glTF writer: " + what);
}

json material_json(const Material& m) {
  json j = {{"pbrMetallicRoughness",
             {{"baseColorFactor", m.base_color}, {"metallicFactor", m.metallic}, {"roughnessFactor", m.roughness}}}};
  if (!m.name.empty()) j["name"] = m.name;
  if (m.base_color[3] < 1.0f) j["alphaMode"] = "BLEND";
  if (m.double_sided) j["doubleSided"] = true;
  return j;
}

json mesh_json(const Document& doc, const Mesh& mesh, Builder& b) {
  json prims = json::array();
  for (const Primitive& p : mesh.primitives) {
    const size_t n = p.positions.size() / 3;
    check(n > 0 && p.positions.size() == 3 * n, "mesh '" + mesh.name + "': positions are not x y z triples");
    check(p.normals.empty() || p.normals.size() == 3 * n, "mesh '" + mesh.name + "': one normal per vertex");
    check(p.colors.empty() || p.colors.size() == 4 * n, "mesh '" + mesh.name + "': one colour per vertex");
    check(!p.indices.empty() && p.indices.size() % 3 == 0, "mesh '" + mesh.name + "': indices are not triangles");
    check(*std::max_element(p.indices.begin(), p.indices.end()) < n, "mesh '" + mesh.name + "': an index past the vertices");
    check(p.material < static_cast<int>(doc.materials.size()), "mesh '" + mesh.name + "': no such material");
    json attributes = {{"POSITION", b.floats(p.positions, 3, kArrayBuffer)}};
    if (!p.normals.empty()) attributes["NORMAL"] = b.floats(p.normals, 3, kArrayBuffer);
    if (!p.colors.empty()) attributes["COLOR_0"] = b.colors(p.colors);
    json j = {{"attributes", attributes}, {"indices", b.indices(p.indices, n)}, {"mode", 4}};
    if (p.material >= 0) j["material"] = p.material;
    prims.push_back(j);
  }
  json j = {{"primitives", prims}};
  if (!mesh.name.empty()) j["name"] = mesh.name;
  return j;
}

json node_json(const Document& doc, const Node& n) {
  json j = json::object();
  if (!n.name.empty()) j["name"] = n.name;
  if (n.mesh >= 0) {
    check(n.mesh < static_cast<int>(doc.meshes.size()), "node '" + n.name + "': no such mesh");
    j["mesh"] = n.mesh;
  }
  for (int c : n.children) check(c >= 0 && c < static_cast<int>(doc.nodes.size()), "node '" + n.name + "': no such child");
  if (!n.children.empty()) j["children"] = n.children;
  if (n.translation != std::array<float, 3>{0, 0, 0}) j["translation"] = n.translation;
  if (n.rotation != std::array<float, 4>{0, 0, 0, 1}) j["rotation"] = n.rotation;
  if (n.scale != std::array<float, 3>{1, 1, 1}) j["scale"] = n.scale;
  return j;
}

json animation_json(const Document& doc, const Animation& a, Builder& b) {
  const size_t n = a.times.size();
  check(n >= 1, "animation '" + a.name + "': no times");
  for (size_t k = 1; k < n; ++k) check(a.times[k] > a.times[k - 1], "animation '" + a.name + "': times do not increase");
  const int input = b.floats(a.times, 1, 0);
  json samplers = json::array(), channels = json::array();
  auto add = [&](int node, const char* path, const std::vector<float>& values, int width) {
    check(values.size() == width * n, "animation '" + a.name + "': one value per time");
    samplers.push_back({{"input", input}, {"output", b.floats(values, width, 0)}, {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", node}, {"path", path}}}});
  };
  for (const Animation::Track& t : a.tracks) {
    check(t.node >= 0 && t.node < static_cast<int>(doc.nodes.size()), "animation '" + a.name + "': no such node");
    if (!t.translations.empty()) add(t.node, "translation", t.translations, 3);
    if (!t.rotations.empty()) add(t.node, "rotation", t.rotations, 4);
  }
  json j = {{"samplers", samplers}, {"channels", channels}};
  if (!a.name.empty()) j["name"] = a.name;
  return j;
}

void put_u32(std::string& s, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

}  // namespace

std::string to_glb(const Document& doc) {
  json gltf = {{"asset", {{"version", "2.0"}, {"generator", doc.generator}}}};
  Builder b(gltf);
  if (!doc.materials.empty()) {
    gltf["materials"] = json::array();
    for (const Material& m : doc.materials) gltf["materials"].push_back(material_json(m));
  }
  if (!doc.meshes.empty()) {
    gltf["meshes"] = json::array();
    for (const Mesh& m : doc.meshes) gltf["meshes"].push_back(mesh_json(doc, m, b));
  }
  gltf["nodes"] = json::array();
  for (const Node& n : doc.nodes) gltf["nodes"].push_back(node_json(doc, n));
  // The root that turns klimt's Z-up world into glTF's Y-up one: -90 degrees about x.
  for (int r : doc.roots) check(r >= 0 && r < static_cast<int>(doc.nodes.size()), "a root that is no node");
  const float h = static_cast<float>(std::sqrt(0.5));
  gltf["nodes"].push_back({{"name", "z_up"}, {"rotation", {-h, 0.0f, 0.0f, h}}, {"children", doc.roots}});
  if (doc.roots.empty()) gltf["nodes"].back().erase("children");
  gltf["scenes"] = json::array({{{"nodes", {doc.nodes.size()}}}});
  gltf["scene"] = 0;
  if (!doc.animations.empty()) {
    gltf["animations"] = json::array();
    for (const Animation& a : doc.animations) gltf["animations"].push_back(animation_json(doc, a, b));
  }
  std::string& bin = b.bin();
  while (bin.size() % 4) bin.push_back('\0');
  if (!bin.empty()) gltf["buffers"] = json::array({{{"byteLength", bin.size()}}});
  if (gltf["bufferViews"].empty()) gltf.erase("bufferViews");
  if (gltf["accessors"].empty()) gltf.erase("accessors");

  std::string text = gltf.dump();
  while (text.size() % 4) text.push_back(' ');
  const size_t total = 12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size());
  check(total < (std::uint64_t{1} << 32), "the file would exceed 4 GiB");
  std::string out;
  out.reserve(total);
  out += "glTF";
  put_u32(out, 2);
  put_u32(out, static_cast<std::uint32_t>(total));
  put_u32(out, static_cast<std::uint32_t>(text.size()));
  out += "JSON";
  out += text;
  if (!bin.empty()) {
    put_u32(out, static_cast<std::uint32_t>(bin.size()));
    out.append("BIN\0", 4);
    out += bin;
  }
  return out;
}

void write_glb(const Document& document, const std::string& path) { write_file_atomically(path, to_glb(document)); }

}  // namespace klimt::gltf
