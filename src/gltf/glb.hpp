// A small writer of glTF 2.0 binary files (.glb): triangle meshes with one material per
// primitive, a node tree, and animations of node translations and rotations. Only what klimt's
// replays need; no textures, skins or morph targets.
//
// The file (glTF 2.0 spec, "GLB File Format Specification"):
//   header   magic "glTF", version 2, total length           (3 x uint32, little endian)
//   chunk 0  length, type "JSON", the glTF JSON, padded with spaces to 4 bytes
//   chunk 1  length, type "BIN\0", the one buffer, padded with zeros to 4 bytes
// Every accessor has its own buffer view, starting at a multiple of 4 bytes; every accessor has
// min and max (the spec requires them for POSITION and for animation inputs). Vertex attributes
// are float32 (COLOR_0: normalized uint8 RGBA); indices uint16 when the vertices allow, else
// uint32; animation samplers are LINEAR over float32 seconds. Units are metres, glTF's frame is
// +Y up: the writer puts one root node "z_up" that turns klimt's +Z-up world into it, with the
// document's nodes as its children.
//
// Checked against Khronos' glTF-Validator in tests/replay (gltf_validator test).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace klimt::gltf {

struct Material {
  std::string name;
  std::array<float, 4> base_color{0.8f, 0.8f, 0.8f, 1.0f};  ///< linear RGB, alpha
  float metallic = 0.0f, roughness = 0.6f;
  bool double_sided = false;
};

/// One run of triangles with one material.
struct Primitive {
  std::vector<float> positions;      ///< x y z per vertex
  std::vector<float> normals;        ///< unit, x y z per vertex (empty: none)
  std::vector<std::uint8_t> colors;  ///< r g b a per vertex, linear (empty: none)
  std::vector<std::uint32_t> indices;  ///< three per triangle, counter-clockwise
  int material = -1;
};

struct Mesh {
  std::string name;
  std::vector<Primitive> primitives;
};

struct Node {
  std::string name;
  int mesh = -1;
  std::vector<int> children;
  std::array<float, 3> translation{0, 0, 0};
  std::array<float, 4> rotation{0, 0, 0, 1};  ///< quaternion x y z w (glTF order)
  std::array<float, 3> scale{1, 1, 1};
};

/// Translation and rotation of nodes over time; every track samples the same times.
struct Animation {
  std::string name;
  std::vector<float> times;  ///< seconds, strictly increasing
  struct Track {
    int node = -1;
    std::vector<float> translations;  ///< x y z per time
    std::vector<float> rotations;     ///< x y z w per time, unit
  };
  std::vector<Track> tracks;
};

struct Document {
  std::string generator = "klimt";
  std::vector<Material> materials;
  std::vector<Mesh> meshes;
  std::vector<Node> nodes;
  std::vector<int> roots;  ///< the scene's top nodes (put under the z_up node)
  std::vector<Animation> animations;
};

/// The .glb bytes of a document. Throws klimt::Error for a document that is not consistent
/// (an index out of range, array sizes that do not match, times that do not increase).
std::string to_glb(const Document& document);

/// Writes to_glb(document) to `path` atomically. Throws klimt::Error naming the path.
void write_glb(const Document& document, const std::string& path);

}  // namespace klimt::gltf
