// What is drawn over the scene: axes and contacts as lit geometry, trails as lines (both faintly
// where they are hidden), FXAA over the part of the picture the items cover, and the labels,
// drawn on the image after the read-back.
#include "renderer_impl.hpp"

namespace klimt::render {

using namespace detail;
using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

// Joins rectangles (x0, y0, x1, y1) whose union is no larger than the two apart, until none are
// left to join: fewer, larger passes over the same pixels, and none drawn twice over much.
void detail::merge_rects(std::vector<std::array<int, 4>>& rects) {
  auto area = [](const std::array<int, 4>& a) { return static_cast<long>(a[2] - a[0]) * (a[3] - a[1]); };
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t i = 0; i < rects.size() && !merged; ++i)
      for (std::size_t j = i + 1; j < rects.size() && !merged; ++j) {
        const std::array<int, 4>&a = rects[i], &b = rects[j];
        const std::array<int, 4> u = {std::min(a[0], b[0]), std::min(a[1], b[1]), std::max(a[2], b[2]),
                                      std::max(a[3], b[3])};
        if (area(u) <= area(a) + area(b)) {
          rects[i] = u;
          rects.erase(rects.begin() + static_cast<std::ptrdiff_t>(j));
          merged = true;
        }
      }
  }
}

// First what is hidden behind the robot or under the ground, faintly (x-ray), then what is in
// view.
void Renderer::Impl::draw_overlays(const Frame& frame) {
  build_overlays(frame);
  const bool any_lines = !frame.trails.empty();
  if (overlay_items.empty() && !any_lines) return;
  overlays_hidden.clear();
  for (const Item& item : overlay_items) overlays_hidden.push_back(&item);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  glDepthFunc(GL_GREATER);
  draw_items(overlays_hidden, true, 0.3);
  if (any_lines) draw_trails(frame, 0.3);
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
  draw_items(overlays_hidden, false, 1.0);
  if (any_lines) {
    glEnable(GL_BLEND);
    draw_trails(frame, 1.0);
    glDisable(GL_BLEND);
  }
}

// Axes and contacts as lit geometry: shafts, arrow heads, dots.
void Renderer::Impl::build_overlays(const Frame& frame) {
  overlay_items.clear();
  auto push = [this](Shape shape, const Vector3d& size, const Isometry3d& X, const Vector4d& rgba) {
    Item item;
    item.shape = shape;
    item.size = size;
    item.X_WG = X;
    item.rgba = rgba;
    item.cast_shadow = false;
    overlay_items.push_back(std::move(item));
  };
  // An arrow along z of X from its origin, of length `length`.
  auto arrow = [&push](const Isometry3d& X, double length, double radius, const Vector4d& rgba) {
    const double head = std::min(0.3 * length, 5.0 * radius);
    const Isometry3d shaft = X * Eigen::Translation3d(0, 0, 0.5 * (length - head));
    push(Shape::Cylinder, Vector3d(radius, radius, length - head), shaft, rgba);
    const Isometry3d tip = X * Eigen::Translation3d(0, 0, length - 0.5 * head);
    push(Shape::Cone, Vector3d(2.2 * radius, 2.2 * radius, head), tip, rgba);
  };
  for (const Axes& a : frame.axes) {
    const double r = 0.035 * a.length;
    for (int k = 0; k < 3; ++k) {
      Isometry3d X = a.X_WF;
      if (k == 0) X.rotate(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()));
      if (k == 1) X.rotate(Eigen::AngleAxisd(-M_PI / 2, Vector3d::UnitX()));
      arrow(X, a.length, r, kAxisColor[k]);
    }
  }
  const double dot = 0.014 * view.radius;
  for (const Contact& c : frame.contacts) {
    Isometry3d X = Isometry3d::Identity();
    X.translation() = c.p_W;
    push(Shape::Sphere, Vector3d::Constant(dot), X, detail::kContactPoint);
    const double length = c.f_W.norm() * frame.contact_force_scale;
    if (length > 2 * dot) {
      X.linear() = detail::rotation_z_to(c.f_W);
      arrow(X, length, 0.5 * dot, detail::kContactForce);
    }
  }
}

// The trails as line strips, with opacity times `alpha`; their width grows with the picture.
void Renderer::Impl::draw_trails(const Frame& frame, double alpha) {
  const float line_width = static_cast<float>(std::max(1.5, height / 270.0));
  glUseProgram(line.id);
  uniform(line.view_proj, view.view_proj);
  glBindVertexArray(line_vao);
  glBindBuffer(GL_ARRAY_BUFFER, line_vbo);
  for (const Trail& t : frame.trails) {
    if (t.points.size() < 2) continue;
    line_points.clear();
    for (const Vector3d& p : t.points)
      line_points.insert(line_points.end(),
                         {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(line_points.size() * sizeof(float)), line_points.data(),
                 GL_STREAM_DRAW);
    glUniform4f(line.color, static_cast<float>(t.rgba[0]), static_cast<float>(t.rgba[1]),
                static_cast<float>(t.rgba[2]), static_cast<float>(t.rgba[3] * alpha));
    glLineWidth(t.width_px > 0 ? static_cast<float>(t.width_px) : line_width);
    glDrawArrays(GL_LINE_STRIP, 0, static_cast<GLsizei>(t.points.size()));
  }
}

// FXAA from the picture texture into the resolve target, only where something is drawn over the
// background (a few pixels around each item, overlay and trail): the sky is smooth and the
// ground's grid anti-aliased in its own shader, so the rest is copied as it is.
void Renderer::Impl::post_pass(const Frame& frame) {
  if (!fxaa) return;
  constexpr int margin = 3;
  fxaa_rects.clear();
  std::array<int, 4> r;
  auto add = [&](const Eigen::AlignedBox3d& box) {
    if (!box.isEmpty() && screen_rect(box, margin, r)) fxaa_rects.push_back(r);
  };
  for (const Item& item : frame.items) add(detail::world_bounds(item));
  for (const Item& item : overlay_items) add(detail::world_bounds(item));
  for (const Trail& t : frame.trails) {
    Eigen::AlignedBox3d box;
    for (const Vector3d& p : t.points) box.extend(p);
    add(box);
  }
  merge_rects(fxaa_rects);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, scene_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo);
  glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  if (fxaa_rects.empty()) return;
  glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
  glViewport(0, 0, width, height);
  glEnable(GL_SCISSOR_TEST);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, scene_tex);
  glUseProgram(fxaa_program.id);
  glBindVertexArray(sky_vao);
  for (const std::array<int, 4>& rect : fxaa_rects) {
    glScissor(rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1]);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  glActiveTexture(GL_TEXTURE0);
  glDisable(GL_SCISSOR_TEST);
}

bool Renderer::Impl::screen_rect(const Eigen::AlignedBox3d& box, int margin, std::array<int, 4>& rect) const {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector4d h = view.view_proj * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)).homogeneous();
    if (!(h.w() > 1e-9)) {  // around or behind the camera: the whole picture
      rect = {0, 0, width, height};
      return true;
    }
    const double px = (0.5 * h.x() / h.w() + 0.5) * width, py = (0.5 * h.y() / h.w() + 0.5) * height;
    x0 = std::min(x0, px), x1 = std::max(x1, px), y0 = std::min(y0, py), y1 = std::max(y1, py);
  }
  auto clamp = [](double v, int hi) { return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(hi))); };
  rect = {clamp(std::floor(x0) - margin, width), clamp(std::floor(y0) - margin, height),
          clamp(std::ceil(x1) + margin, width), clamp(std::ceil(y1) + margin, height)};
  return rect[2] > rect[0] && rect[3] > rect[1];
}

// Labels on the read-back image (top-down rows): a white dot at the point, the text in a box
// beside it, moved down past the labels already placed.
void Renderer::Impl::draw_labels(const Frame& frame, const Camera& camera, Image& out) {
  if (frame.labels.empty()) return;
  const int scale = std::max(1, static_cast<int>(std::lround(height / 360.0)));
  const int pad = scale;
  const int box_h = detail::kGlyphHeight * scale + 2 * pad;
  std::vector<std::array<int, 4>> placed;  // x0, y0, x1, y1 of the boxes so far
  for (const Label& l : frame.labels) {
    const auto p = project(camera, width, height, l.p_W);
    if (!p || l.text.empty()) continue;
    const int px = static_cast<int>(std::lround(p->x())), py = static_cast<int>(std::lround(p->y()));
    const int box_w = static_cast<int>(l.text.size()) * (detail::kGlyphWidth + 1) * scale - scale + 2 * pad;
    int x0 = px + 3 * scale, y0 = py - box_h - 2 * scale;
    // Greedy layout: move down past every label already placed that it would overlap.
    for (int tries = 0; tries < 64; ++tries) {
      bool clash = false;
      for (const auto& r : placed)
        if (x0 < r[2] && x0 + box_w > r[0] && y0 < r[3] && y0 + box_h > r[1]) {
          y0 = r[3] + scale;
          clash = true;
        }
      if (!clash) break;
    }
    placed.push_back({x0, y0, x0 + box_w, y0 + box_h});
    // A small white dot marks the point itself.
    for (int dy = -scale; dy <= scale; ++dy)
      for (int dx = -scale; dx <= scale; ++dx) {
        const int xx = px + dx, yy = py + dy;
        if (xx < 0 || yy < 0 || xx >= out.width || yy >= out.height) continue;
        std::uint8_t* q = out.at(xx, yy);
        q[0] = q[1] = q[2] = 255;
      }
    draw_text(out, x0 + pad, y0 + pad, l.text, scale);
  }
}

}  // namespace klimt::render
