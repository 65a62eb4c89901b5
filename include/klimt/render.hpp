// Offscreen rendering: robots as pictures and videos, without a display or a GPU.
//
// Two steps. First a plain frame description (render::Frame) is built from a Model and the poses
// of a Data: meshes and primitives with their world poses and colours, and overlays (axes of
// frames, trails, contacts, labels). It holds no GL state, so it can be tested without GL and
// drawn by other back ends. Then a Renderer (OSMesa, OpenGL 3.3 core, llvmpipe) draws it into an
// Image, which goes to a PNG file, a numbered PNG sequence, an MP4 (H.264) or a GIF.
//
//   Model m = compile(load_robot("panda.urdf"));
//   Data d(m);
//   fk(m, d, q);
//   render::Frame frame = render::build_frame(m, d);
//   render::Renderer renderer(1280, 720);
//   render::write_png(renderer.render(frame, render::auto_frame(frame, 1280.0 / 720)), "panda.png");
//
// Videos: build the frame once, then per video frame fk(), update_poses() and render() into the
// same Image; meshes are loaded and uploaded once, and only uniforms change from frame to frame.
//
// Colours are sRGB with alpha in [0, 1]. Poses follow klimt's monogram notation: X_WG is the pose
// of a geometry G in the world W, X_BG the same in its body B.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"

namespace klimt::render {

// ---- Meshes ------------------------------------------------------------------------------

/// One vertex as the renderer uploads it: position and unit normal in the mesh frame (the file's
/// scale and node transforms applied), colour as sRGB bytes (the material's diffuse colour
/// times the vertex colour; white where the file gives neither).
struct Vertex {
  float position[3];
  float normal[3];
  std::uint8_t rgba[4];
};

/// A triangle mesh read from a file (assimp: STL, OBJ+MTL, DAE, glTF/GLB, PLY, X3D, ...).
struct Mesh {
  /// A run of triangles with one material.
  struct Part {
    std::uint32_t first_index = 0, index_count = 0;
    /// The file gives this part its own colour (a material other than assimp's default, or
    /// vertex colours): it keeps it, as in RViz. Otherwise the item's colour applies.
    bool has_color = false;
    /// The colours vary from vertex to vertex (the file has vertex colours); otherwise every
    /// vertex of the part carries `color`.
    bool vertex_colors = false;
    float color[4] = {1, 1, 1, 1};  ///< the material's colour (sRGB, alpha), when has_color
    float specular = 0.3f;    ///< specular strength, 0..1
    float shininess = 48.0f;  ///< Blinn-Phong exponent
    bool transparent = false; ///< the material's opacity is below 1
  };
  std::string path;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  std::vector<Vertex> vertices;
  /// Triangles, counter-clockwise seen from outside (a mirroring scale flips them back).
  std::vector<std::uint32_t> indices;
  std::vector<Part> parts;
  /// A coarser version of the mesh for when its triangles are smaller than a pixel: the same
  /// vertices, fewer triangles (quadric edge collapse, meshoptimizer), one index run per part.
  struct Lod {
    /// How far the full mesh lies from this level, metres (scale applied): the largest distance
    /// of a full-mesh vertex from the level's triangles, measured when the mesh is loaded, and at
    /// least the error of the level before.
    double error = 0;
    std::vector<std::uint32_t> indices;
    /// (first index, index count) in `indices`, one per entry of Mesh::parts.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> parts;
    std::size_t triangles() const { return indices.size() / 3; }
  };
  /// Coarser levels, finer to coarser (increasing error, fewer triangles); empty for small meshes
  /// and primitives. The renderer picks the coarsest whose error stays under
  /// RenderOptions::lod_pixels on the picture.
  std::vector<Lod> lods;
  Eigen::AlignedBox3d bounds;  ///< in the mesh frame, scale applied
  /// Every edge is shared by exactly two triangles of opposite orientation (a closed, oriented
  /// surface).
  bool closed = false;
  /// Consistently oriented outward (positive volume) and closed but for small gaps (under 5 % of
  /// its edges on a border), as CAD exports are: back faces cannot be seen and are culled.
  bool solid = false;
  std::size_t triangles() const { return indices.size() / 3; }
};
using MeshHandle = std::shared_ptr<const Mesh>;

/// Reads a mesh file and applies `scale` (per axis, negative values mirror and keep the
/// triangles' outward orientation). Collada (.dae) files are read as ROS tools read them: the
/// `<up_axis>` rotation assimp would add is not applied (URDF meshes are authored for that),
/// their `<unit>` is. Throws klimt::Error naming the file when it cannot be read or has no
/// triangles.
MeshHandle load_mesh(const std::string& path, const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

/// Meshes loaded once per (file, scale) and shared by every frame and renderer. Thread-safe.
class MeshCache {
 public:
  MeshHandle get(const std::string& path, const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());
  std::size_t size() const;
  void clear();
  /// The process-wide cache build_frame() uses unless told otherwise.
  static MeshCache& shared();

 private:
  mutable std::mutex mutex_;
  std::unordered_map<std::string, MeshHandle> meshes_;
};

// ---- The frame description ---------------------------------------------------------------

enum class Shape {
  Mesh,
  Box,       ///< size: edge lengths, centred
  Cylinder,  ///< size: (radius, radius, length), along z, centred
  Sphere,    ///< size: (radius, radius, radius)
  Capsule,   ///< size: (radius, radius, length of the straight part), along z, centred
  Cone,      ///< size: (base radius, base radius, height), along z from the base to the tip, centred
};

/// Where an item came from.
enum class Source {
  Visual,     ///< the link's visual geometry
  Collision,  ///< the link's collision geometry (it has no visual)
  Generated,  ///< made from the kinematic parameters (the link has neither)
  Object,     ///< added by the caller (scene objects, obstacles)
};

/// One thing to draw.
struct Item {
  Shape shape = Shape::Box;
  MeshHandle mesh;  ///< Shape::Mesh
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();  ///< world pose of the geometry frame
  /// Colour of the surfaces that have none of their own (primitives, meshes without materials).
  Eigen::Vector4d rgba{0.8, 0.8, 0.8, 1.0};
  bool override_material = false;  ///< rgba replaces the mesh's own colours too
  bool cast_shadow = true;
  Source source = Source::Object;
  int body = -1;  ///< the body that carries it (update_poses() moves it); -1: fixed in the world
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();  ///< its pose in that body
  std::string name;  ///< the link's name, or the caller's
};

/// RGB axes of a frame (x red, y green, z blue).
struct Axes {
  Eigen::Isometry3d X_WF = Eigen::Isometry3d::Identity();
  double length = 0.1;  ///< metres
  std::string name;
  int body = -1;   ///< update_poses(): follows this body ...
  int frame = -1;  ///< ... or this end effector (Model::frames)
};

/// A polyline in the world, e.g. the path the TCP took.
struct Trail {
  std::vector<Eigen::Vector3d> points;
  Eigen::Vector4d rgba{1.0, 0.25, 0.55, 1.0};
  double width_px = 0;  ///< line width in pixels; 0: about image height / 270
};

/// A contact point with the force that acts there (drawn as a dot and an arrow).
struct Contact {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_W = Eigen::Vector3d::Zero();  ///< newtons
};

/// Text at a point (always on top, laid out so that labels do not overlap).
struct Label {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  std::string text;
  int body = -1;                                  ///< update_poses(): follows this body
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();  ///< the point in that body
};

/// The ground plane with its grid.
struct Ground {
  bool visible = true;
  double z = 0;        ///< height of the plane in the world
  double spacing = 0;  ///< grid spacing in metres; 0: from the stage's size (0.1 m for a 1 m robot)
  /// The stage: the sphere the ground's size, grid and haze are made for. build_frame sets it
  /// to the robot's bounds at the pose it is built in, so that the ground stays put while the
  /// robot moves (and the renderer can keep it). radius 0: the bounds of each picture's items.
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0;
};

/// Everything one picture shows.
struct Frame {
  std::vector<Item> items;
  std::vector<Axes> axes;
  std::vector<Trail> trails;
  std::vector<Contact> contacts;
  std::vector<Label> labels;
  Ground ground;
  double contact_force_scale = 0.005;  ///< arrow length per newton, metres

  Item& add_box(const Eigen::Vector3d& size, const Eigen::Isometry3d& X_WG, const Eigen::Vector4d& rgba);
  Item& add_cylinder(double radius, double length, const Eigen::Isometry3d& X_WG, const Eigen::Vector4d& rgba);
  Item& add_sphere(double radius, const Eigen::Vector3d& p_W, const Eigen::Vector4d& rgba);
  Item& add_capsule(double radius, double length, const Eigen::Isometry3d& X_WG, const Eigen::Vector4d& rgba);
  Item& add_cone(double radius, double height, const Eigen::Isometry3d& X_WG, const Eigen::Vector4d& rgba);
  Item& add_mesh(MeshHandle mesh, const Eigen::Isometry3d& X_WG,
                 const Eigen::Vector4d& rgba = Eigen::Vector4d(0.8, 0.8, 0.8, 1.0));
  /// A klimt Geometry (as in a link's visual list) placed by its origin in a frame at X_WB.
  /// Meshes come from `cache` (the shared one when null). Throws klimt::Error for a bad mesh.
  Item& add_geometry(const Geometry& geometry, const Eigen::Isometry3d& X_WB, const Eigen::Vector4d& rgba,
                     MeshCache* cache = nullptr);
  Axes& add_axes(const Eigen::Isometry3d& X_WF, double length, const std::string& name = "");
  Trail& add_trail(std::vector<Eigen::Vector3d> points,
                   const Eigen::Vector4d& rgba = Eigen::Vector4d(1.0, 0.25, 0.55, 1.0));
  Contact& add_contact(const Eigen::Vector3d& p_W, const Eigen::Vector3d& f_W);
  Label& add_label(const Eigen::Vector3d& p_W, const std::string& text);

  /// World bounding box of the items (and trails); empty when there are none.
  Eigen::AlignedBox3d bounds() const;
};

enum class GeometrySource {
  /// Per link: its visual geometry; without visuals its collision geometry; without either,
  /// geometry generated from the kinematic parameters, except for massless links of a model
  /// that has geometry elsewhere (frames such as tool0, carrier links of a mobile base).
  Auto,
  Visual,     ///< visual geometry only
  Collision,  ///< collision geometry only
  Generated,  ///< generated geometry for every link (a kinematic skeleton view)
};

struct FrameOptions {
  GeometrySource geometry = GeometrySource::Auto;
  /// Axes at the TCPs: the end effectors, or (URDF robots have none) the leaf links without
  /// geometry behind a movable joint (tool0, panda_hand_tcp), or else every leaf link.
  bool tcp_axes = false;
  /// Axes at these links or end effectors as well (throws klimt::Error for an unknown name).
  std::vector<std::string> axes_frames;
  double axes_length = 0;  ///< metres; 0: from the chain's reach
  bool joint_labels = false;  ///< the independent joints' names at their frames
  MeshCache* cache = nullptr;  ///< null: MeshCache::shared()
};

/// The frame description of a model at the poses in `data` (call fk() first). Items carry their
/// body and pose in it, so update_poses() moves them for new poses. Throws klimt::Error for a
/// mesh that cannot be read or an unknown name in options.axes_frames.
Frame build_frame(const Model& model, const Data& data, const FrameOptions& options = {});

/// Moves the items, axes and labels of a frame built by build_frame() to the poses in `data`
/// (objects, trails and contacts stay). No allocation.
void update_poses(Frame& frame, const Model& model, const Data& data);

/// The triangles the renderer draws for an item, in its geometry frame (X_WG not applied): its
/// mesh as loaded, or the renderer's tessellation of its primitive scaled to its size, one Part
/// per material (primitives: one, without a colour of its own). With max_triangles > 0, a mesh
/// over that many triangles comes as the finest of its Mesh::lods within it (else the coarsest),
/// the vertices that level does not use dropped. For exporters (replay.glb).
Mesh item_mesh(const Item& item, std::size_t max_triangles = 0);

/// The TCPs as FrameOptions::tcp_axes chooses them.
std::vector<FrameId> tcp_frames(const Model& model);

/// A characteristic size of a chain: the longest path from a base through the joint frames to a
/// leaf or end effector (metres, independent of the pose). Generated geometry is sized from it.
double chain_reach(const Model& model);

// ---- Cameras ------------------------------------------------------------------------------

struct Camera {
  Eigen::Vector3d position{2.0, -1.5, 1.2};
  Eigen::Vector3d target{0.0, 0.0, 0.4};
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  double fov_deg = 40;  ///< vertical field of view, degrees
  double near = 0, far = 0;  ///< clip distances in metres; 0: from the scene

  static Camera look_at(const Eigen::Vector3d& position, const Eigen::Vector3d& target,
                        const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ(), double fov_deg = 40);
  /// On a sphere around `target`: azimuth about world z from +x, elevation above the xy plane
  /// (degrees), up = world z.
  static Camera orbit(const Eigen::Vector3d& target, double distance, double azimuth_deg, double elevation_deg,
                      double fov_deg = 40);
  /// The same view moved so that it looks at `p_W` (following a frame: pass its origin).
  Camera following(const Eigen::Vector3d& p_W) const;
  double distance() const { return (target - position).norm(); }
  double azimuth_deg() const;
  double elevation_deg() const;
  /// World -> camera (OpenGL convention: looking along -z, y up).
  Eigen::Matrix4d view() const;
  /// Perspective projection for `aspect` = width / height.
  Eigen::Matrix4d projection(double aspect, double near, double far) const;
};

/// A camera from the direction (azimuth, elevation) that fits the whole frame, centred, into an
/// image of `aspect` = width / height, with a small margin.
Camera auto_frame(const Frame& frame, double aspect, double azimuth_deg = 35, double elevation_deg = 22,
                  double fov_deg = 40);
/// The same, keeping the view direction, up and field of view of `camera`.
Camera fit(const Frame& frame, double aspect, const Camera& camera);

/// Pixel coordinates (x right, y down, pixel centres at .5) of a world point in a width x height
/// image; nullopt behind the camera.
std::optional<Eigen::Vector2d> project(const Camera& camera, int width, int height, const Eigen::Vector3d& p_W);

// ---- Images -------------------------------------------------------------------------------

/// Pixels, rows top-down, `channels` (3: RGB, 4: RGBA) bytes each.
struct Image {
  int width = 0, height = 0, channels = 3;
  std::vector<std::uint8_t> pixels;
  Image() = default;
  Image(int width, int height, int channels = 3);
  std::uint8_t* at(int x, int y) { return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels; }
  const std::uint8_t* at(int x, int y) const {
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
};

/// Writes a PNG atomically (a temporary file, then rename). Throws klimt::Error naming the path.
void write_png(const Image& image, const std::string& path);
/// The PNG file's bytes in memory, compressed for speed over size (pictures sent over a socket:
/// the server's Render). Throws klimt::Error for an empty or inconsistent image.
std::string encode_png(const Image& image);
/// Reads a PNG (8-bit gray, RGB or RGBA, with or without alpha; palettes expanded) as RGB or RGBA.
Image read_png(const std::string& path);

/// How two images of the same size differ.
struct ImageDifference {
  double mean_abs = 0;        ///< mean absolute difference per channel (0..255), the worst channel
  double fraction_over = 0;   ///< fraction of pixels where some channel differs by more than `threshold`
  int max_abs = 0;            ///< largest difference of any channel
};
/// Compares the colour channels; throws klimt::Error when the sizes differ.
ImageDifference compare_images(const Image& a, const Image& b, int threshold = 32);

/// Draws `text` with klimt's built-in 5x9 pixel font, `scale` pixels per font pixel, its top-left
/// corner at (x, y), on a translucent dark box. Characters outside printable ASCII show as '?'.
void draw_text(Image& image, int x, int y, const std::string& text, int scale,
               const Eigen::Vector4d& rgba = Eigen::Vector4d(1, 1, 1, 1));

// ---- The renderer -------------------------------------------------------------------------

struct RenderOptions {
  /// Anti-aliasing: FXAA, a post pass over the part of the picture the items cover (the default),
  /// or MSAA with `samples` > 1 (4: smoother edges, at a higher cost per triangle on llvmpipe).
  /// MSAA takes precedence. What each costs: bench/README.md (bench_render).
  bool fxaa = true;
  int samples = 1;          ///< MSAA samples per pixel (1: none; llvmpipe offers up to 4)
  /// Texels per side of the shadow map; 0: from the image size (1024 up to 1024 pixels, then
  /// 2048); -1: no shadows.
  int shadow_map = 0;
  /// Direction the sunlight travels, world frame (from above, from the +x, -y side: the front left
  /// of the default camera's view).
  Eigen::Vector3d light_direction{-0.35, 0.45, -1.0};
  bool sky = true;          ///< sky gradient; false: a plain light background
  /// Level of detail: a mesh is drawn with the coarsest of its Mesh::lods whose error, seen from
  /// the camera at the item's nearest point, is at most this many pixels (in the shadow pass:
  /// twice as many shadow-map texels, whose edges are filtered over two). 0: always the full
  /// mesh.
  double lod_pixels = 1.0;
  /// Keep the sky and the unshadowed ground while the camera and the stage stay, and draw only
  /// the ground's shadowed part again (not with MSAA). false: all of it for every picture; the
  /// pixels are the same.
  bool keep_background = true;
};

/// Draws frames offscreen with OSMesa (OpenGL 3.3 core; llvmpipe, no display or GPU). Blinn-Phong
/// lighting with one directional light, PCF shadow mapping, hemisphere ambient, FXAA or MSAA, a
/// ground grid and a sky gradient. Meshes are uploaded once (per Mesh) and kept; same frame and
/// camera give the same pixels. One renderer per thread (create and use it on that thread).
class Renderer {
 public:
  /// Creates the GL context and buffers. Throws klimt::Error with the reason when OSMesa cannot
  /// give an OpenGL 3.3 core context or the size is not possible.
  Renderer(int width, int height, const RenderOptions& options = {});
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const;
  int height() const;
  /// Renders into a new RGB image.
  Image render(const Frame& frame, const Camera& camera);
  /// Renders into `out` (resized to RGB width x height; no allocation once it has that size).
  void render(const Frame& frame, const Camera& camera, Image& out);
  /// GL_RENDERER and GL_VERSION of the context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Core Profile) Mesa 22.3.6".
  std::string gl_info() const;
  /// Meshes uploaded so far.
  std::size_t uploaded_meshes() const;
  /// What the last render() drew: triangles of the picture pass (items and overlays, after the
  /// level-of-detail choice) and those drawn into the shadow map (0 when it was reused; casters
  /// at rest that were kept from an earlier picture are not drawn again).
  struct Stats {
    std::size_t triangles = 0, shadow_triangles = 0;
    /// The sky and ground were those of the picture before (same camera and stage; not with
    /// MSAA), only the shadows on the ground were drawn again.
    bool background_reused = false;
  };
  const Stats& last_stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- Videos and sequences -----------------------------------------------------------------

enum class VideoFormat {
  Mp4,          ///< H.264 (libx264 through libavcodec/libavformat, in-process), yuv420p
  Gif,          ///< animated GIF: one 256-colour palette from the first frame, ordered dithering
  PngSequence,  ///< numbered PNG files: the path holds a printf pattern such as frame_%04d.png
};

/// The format a path asks for: .mp4, .gif, or a path with a %d pattern (%04d, ...). Throws
/// klimt::Error for anything else.
VideoFormat video_format(const std::string& path);
/// The file name of frame `index` of a PNG sequence pattern ("out/frame_%04d.png", 7 ->
/// "out/frame_0007.png"). Throws klimt::Error for a pattern without exactly one %d conversion.
std::string sequence_path(const std::string& pattern, int index);

struct VideoOptions {
  double fps = 30;
  int crf = 20;                     ///< H.264 quality (0 lossless .. 51; 18-23 look good)
  /// x264 preset (veryfast, superfast, ultrafast, ...: faster presets give larger files); the
  /// encoding speed of the default is measured in bench/README.md (bench_render encode/...).
  std::string preset = "veryfast";
};

/// Writes frames of one size to an MP4, a GIF or a PNG sequence. An MP4 or GIF appears
/// (atomically) at finish(); a writer destroyed before finish() leaves nothing behind. A PNG
/// sequence writes each frame (atomically) as it is added. H.264 needs even sizes: odd widths or
/// heights are padded by one pixel (the last column or row repeated).
class VideoWriter {
 public:
  /// Throws klimt::Error for an unknown format, a bad size or fps, or an encoder that cannot start.
  VideoWriter(const std::string& path, int width, int height, const VideoOptions& options = {});
  ~VideoWriter();
  VideoWriter(VideoWriter&&) noexcept;
  VideoWriter& operator=(VideoWriter&&) noexcept;

  /// Adds one frame (RGB or RGBA, the writer's size). Throws klimt::Error on a size mismatch or
  /// after finish().
  void add(const Image& image);
  /// Flushes and closes the file. Throws klimt::Error naming the path when writing fails.
  void finish();
  int frames() const;
  VideoFormat format() const;
  const std::string& path() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace klimt::render
