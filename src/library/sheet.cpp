// Pictures of catalogue entries: one robot, a contact sheet of many, and the side view of a
// workspace (klimt::run: it draws with the renderer and with the run's plotting path).
#include <algorithm>
#include <cmath>

#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/library.hpp"
#include "klimt/render.hpp"
#include "run/internal.hpp"

namespace klimt::library {
namespace {

// The robot at its initial pose, framed from the front left as `klimt render` frames it.
render::Image picture(render::Renderer& renderer, const Model& m) {
  Data d(m);
  fk(m, d, m.q_initial);
  const render::Frame frame = render::build_frame(m, d);
  const double aspect = static_cast<double>(renderer.width()) / renderer.height();
  return renderer.render(frame, render::auto_frame(frame, aspect));
}

}  // namespace

void write_picture(const Model& model, const std::string& png, int width, int height) {
  render::Renderer renderer(width, height);
  render::write_png(picture(renderer, model), png);
}

void write_contact_sheet(const std::vector<Entry>& entries, const std::string& png, int columns, int tile) {
  if (entries.empty()) throw Error(png + ": a contact sheet needs at least one entry");
  if (columns < 1 || tile < 32) throw Error(png + ": contact sheet: columns >= 1 and tiles of 32 pixels or more");
  const int n = static_cast<int>(entries.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  render::Image sheet(cols * tile, rows * tile);
  std::fill(sheet.pixels.begin(), sheet.pixels.end(), std::uint8_t{255});
  render::Renderer renderer(tile, tile);
  for (int i = 0; i < n; ++i) {
    const render::Image img = picture(renderer, compile(load_robot(entries[i].path)));
    const int ox = (i % cols) * tile, oy = (i / cols) * tile;
    for (int y = 0; y < tile; ++y)
      std::copy(img.at(0, y), img.at(0, y) + tile * 3, sheet.at(ox, oy + y));
    render::draw_text(sheet, ox + 4, oy + 4, entries[i].name, tile >= 200 ? 2 : 1);
  }
  render::write_png(sheet, png);
}

void write_workspace_plot(const Workspace& w, const std::optional<double>& datasheet_reach, const std::string& title,
                          const std::string& png) {
  // Mirror the section so that the side view shows both sides of axis 1, as datasheets draw it.
  std::vector<double> x, z;
  x.reserve(2 * w.r.size());
  z.reserve(2 * w.r.size());
  for (std::size_t i = 0; i < w.r.size(); ++i) {
    x.push_back(w.r[i]);
    z.push_back(w.z[i]);
    x.push_back(-w.r[i]);
    z.push_back(w.z[i]);
  }
  std::vector<run::ScatterCurve> curves;
  auto circle = [&](double radius, const std::string& label, bool dashed) {
    run::ScatterCurve c;
    c.label = label;
    c.dashed = dashed;
    // About the reach centre (a shoulder), where it lies in the side view.
    for (int k = 0; k <= 360; ++k) {
      const double t = 2 * M_PI * k / 360.0;
      c.x.push_back(w.centre_r + radius * std::cos(t));
      c.y.push_back(w.centre_z + radius * std::sin(t));
    }
    curves.push_back(std::move(c));
  };
  char buf[64];
  std::snprintf(buf, sizeof buf, "sampled reach %.3f m", w.reach);
  if (w.from == "axis1") {
    // A reach from axis 1 is a radius: two vertical lines at +-reach.
    for (double sgn : {1.0, -1.0}) {
      run::ScatterCurve c;
      c.x = {sgn * w.reach, sgn * w.reach};
      c.y = {w.z_min, w.z_max};
      c.label = sgn > 0 ? buf : "";
      curves.push_back(c);
      if (datasheet_reach) {
        run::ScatterCurve s;
        s.x = {sgn * *datasheet_reach, sgn * *datasheet_reach};
        s.y = {w.z_min, w.z_max};
        s.dashed = true;
        std::snprintf(buf, sizeof buf, "datasheet reach %.3f m", *datasheet_reach);
        s.label = sgn > 0 ? buf : "";
        curves.push_back(s);
      }
    }
  } else {
    circle(w.reach, buf, false);
    if (datasheet_reach) {
      std::snprintf(buf, sizeof buf, "datasheet reach %.3f m", *datasheet_reach);
      circle(*datasheet_reach, buf, true);
    }
  }
  run::write_scatter_plot(png, title, "r: distance from axis 1 [m]", "z: along axis 1 [m]", x, z, curves);
}

}  // namespace klimt::library
