// Pieces of klimt::render shared between its files (not part of the public API).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "klimt/render.hpp"

namespace klimt::render::detail {

// ---- Primitives (primitives.cpp) -----------------------------------------------------------
// Unit shapes as meshes, centred at the origin along z: box of edge 1, cylinder and cone of
// radius 1 and length 1, sphere of radius 1. A capsule cannot be scaled without distorting its
// ends, so it is made per ratio length / radius, with radius 1.
const Mesh& unit_box();
const Mesh& unit_cylinder();
const Mesh& unit_sphere();
const Mesh& unit_cone();
MeshHandle capsule(double length_over_radius);

/// The scale that takes the unit primitive of `item` to its size (not for meshes and capsules:
/// capsules scale uniformly by their radius).
Eigen::Vector3d primitive_scale(const Item& item);

/// Bounding box of an item in its geometry frame.
Eigen::AlignedBox3d local_bounds(const Item& item);
/// World bounding box of an item.
Eigen::AlignedBox3d world_bounds(const Item& item);

// ---- Mesh post-processing (mesh.cpp) --------------------------------------------------------
/// Computes Mesh::bounds and Mesh::closed from the vertices and indices.
void finish_mesh(Mesh& mesh);

/// Orders each part's triangles for vertex reuse and fills Mesh::lods (see there). Meshes under
/// 2,000 triangles get no levels: drawing them costs little either way.
void build_lods(Mesh& mesh);

/// A rotation that takes z to the direction of `v` (identity for a zero vector).
inline Eigen::Matrix3d rotation_z_to(const Eigen::Vector3d& v) {
  const double n = v.norm();
  if (!(n > 0)) return Eigen::Matrix3d::Identity();
  const Eigen::Vector3d a = v / n;
  const Eigen::Vector3d axis = Eigen::Vector3d::UnitZ().cross(a);
  const double s = axis.norm(), c = a.z();
  if (s < 1e-12) return c > 0 ? Eigen::Matrix3d::Identity() : Eigen::Matrix3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  return Eigen::AngleAxisd(std::atan2(s, c), axis / s).toRotationMatrix();
}

// ---- Colours ---------------------------------------------------------------------------------
inline std::array<std::uint8_t, 4> to_bytes(const Eigen::Vector4d& rgba) {
  std::array<std::uint8_t, 4> b{};
  for (int i = 0; i < 4; ++i) {
    const double v = rgba[i] < 0 ? 0 : (rgba[i] > 1 ? 1 : rgba[i]);
    b[i] = static_cast<std::uint8_t>(v * 255.0 + 0.5);
  }
  return b;
}

// Default colours: light grey links, dark joints, a warm orange for generated links.
inline const Eigen::Vector4d kDefaultLink{0.80, 0.80, 0.82, 1.0};
inline const Eigen::Vector4d kGeneratedLink{0.93, 0.50, 0.13, 1.0};
inline const Eigen::Vector4d kGeneratedJoint{0.20, 0.21, 0.23, 1.0};
inline const Eigen::Vector4d kContactPoint{0.90, 0.12, 0.10, 1.0};
inline const Eigen::Vector4d kContactForce{1.00, 0.78, 0.10, 1.0};

// ---- Font (font.cpp) ------------------------------------------------------------------------
/// Rows of the 5x9 glyph (7 rows above the baseline, 2 below) of a printable ASCII character
/// (bit 4 = leftmost column); '?' for anything else.
const std::array<std::uint8_t, 9>& glyph(char c);
inline constexpr int kGlyphWidth = 5, kGlyphHeight = 9;

// ---- Files (image.cpp) -----------------------------------------------------------------------
/// A unique temporary name beside `path` (same folder, so that a rename is atomic).
std::string temporary_path(const std::string& path);
/// write_png with a choice of speed over size (PNG sequences).
void write_png(const Image& image, const std::string& path, bool fast);

// ---- GIF (gif.cpp) ----------------------------------------------------------------------------
/// An animated GIF written to an open file: one global 256-colour palette from the first frame
/// (median cut), ordered dithering, only the rectangle that changed from frame to frame.
class GifEncoder {
 public:
  GifEncoder(std::FILE* file, int width, int height, double fps);
  ~GifEncoder();
  GifEncoder(const GifEncoder&) = delete;
  GifEncoder& operator=(const GifEncoder&) = delete;
  void add(const Image& image);
  /// Writes the last frame and the trailer; false when writing failed.
  bool finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace klimt::render::detail

namespace klimt::render::shaders {
extern const char* const scene_vert;
extern const char* const scene_frag;
extern const char* const shadow_vert;
extern const char* const shadow_frag;
extern const char* const sky_vert;
extern const char* const sky_frag;
extern const char* const ground_vert;
extern const char* const ground_frag;
extern const char* const line_vert;
extern const char* const line_frag;
extern const char* const post_vert;
extern const char* const fxaa_frag;
}  // namespace klimt::render::shaders
