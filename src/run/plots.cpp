// Plots of a run with PLplot's pngcairo device: one panel per independent joint, planned against
// simulated positions, velocities and torques with their limits, and the tracking error.
#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "klimt/error.hpp"
#include "run/internal.hpp"

namespace klimt::run {
namespace {

enum Colour { kBackground = 0, kAxes = 1, kPlanned = 2, kSimulated = 3, kLimit = 4, kGrid = 5 };

void check_device() {
  static bool ok = [] {
    const char** menu = nullptr;
    const char** names = nullptr;
    int n = 64;
    std::vector<const char*> m(64), d(64);
    menu = m.data();
    names = d.data();
    plgDevs(&menu, &names, &n);
    for (int i = 0; i < n; ++i)
      if (names[i] && std::strcmp(names[i], "pngcairo") == 0) return true;
    return false;
  }();
  if (!ok) throw Error("plots: PLplot has no pngcairo device (install plplot-driver-cairo)");
}

struct Series {
  std::vector<double> planned, simulated;
  double lower = kInf, upper = -kInf;  ///< a band of limits to draw (+-limit), when finite
};

// One figure: a grid of panels, one per joint.
void figure(const std::string& path, const std::string& quantity, const std::vector<std::string>& titles,
            const std::vector<double>& t, const std::vector<Series>& series, bool planned) {
  const int n = static_cast<int>(series.size());
  const int nx = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n)))));
  const int ny = std::max(1, (n + nx - 1) / nx);
  PLINT stream = 0;
  plmkstrm(&stream);
  plsdev("pngcairo");
  plsfnam(path.c_str());
  plspage(0, 0, 480 * nx, 340 * ny, 0, 0);
  plscmap0n(16);
  plscol0(kBackground, 255, 255, 255);
  plscol0(kAxes, 30, 30, 30);
  plscol0(kPlanned, 31, 119, 180);
  plscol0(kSimulated, 214, 39, 40);
  plscol0(kLimit, 110, 110, 110);
  plscol0(kGrid, 215, 215, 215);
  plssub(nx, ny);
  plinit();
  plschr(0, 0.9);
  const double t0 = t.empty() ? 0 : t.front(), t1 = t.empty() ? 1 : std::max(t.back(), t0 + 1e-6);
  for (int p = 0; p < n; ++p) {
    const Series& s = series[p];
    double lo = kInf, hi = -kInf;
    for (const std::vector<double>* v : {&s.planned, &s.simulated})
      for (double x : *v)
        if (std::isfinite(x)) {
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
    if (std::isfinite(s.lower)) lo = std::min(lo, s.lower);
    if (std::isfinite(s.upper)) hi = std::max(hi, s.upper);
    if (!std::isfinite(lo)) lo = -1, hi = 1;
    const double pad = std::max(1e-9, 0.06 * (hi - lo));
    if (hi - lo < 1e-9) {
      lo -= 1e-3;
      hi += 1e-3;
    }
    pladv(0);
    plvsta();
    plwind(t0, t1, lo - pad, hi + pad);
    plcol0(kGrid);
    plwidth(0.5);
    plbox("g", 0, 0, "g", 0, 0);
    plcol0(kAxes);
    plwidth(1);
    plbox("bcnst", 0, 0, "bcnstv", 0, 0);
    pllab("t [s]", "", titles[p].c_str());
    const int count = static_cast<int>(t.size());
    if (std::isfinite(s.lower) || std::isfinite(s.upper)) {
      plcol0(kLimit);
      pllsty(2);
      for (double y : {s.lower, s.upper}) {
        if (!std::isfinite(y)) continue;
        const double xs[2] = {t0, t1}, ys[2] = {y, y};
        plline(2, xs, ys);
      }
      pllsty(1);
    }
    if (planned && count > 1) {
      plcol0(kPlanned);
      plwidth(2.2);
      plline(count, t.data(), s.planned.data());
    }
    if (count > 1) {
      plcol0(kSimulated);
      plwidth(1.2);
      plline(count, t.data(), s.simulated.data());
    }
    if (p == 0) {
      // The legend, in the first panel.
      std::vector<const char*> text;
      std::vector<PLINT> opts, colours, styles, text_colours;
      std::vector<PLFLT> widths;
      auto entry = [&](const char* label, int colour, int style, double width) {
        text.push_back(label);
        opts.push_back(PL_LEGEND_LINE);
        colours.push_back(colour);
        styles.push_back(style);
        widths.push_back(width);
        text_colours.push_back(kAxes);
      };
      if (planned) entry("planned", kPlanned, 1, 2.2);
      entry(planned ? "simulated" : quantity.c_str(), kSimulated, 1, 1.2);
      if (std::isfinite(s.lower) || std::isfinite(s.upper)) entry("limit", kLimit, 2, 1);
      PLFLT w = 0, h = 0;
      pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, PL_POSITION_TOP | PL_POSITION_RIGHT | PL_POSITION_INSIDE,
               0.01, 0.01, 0.12, kBackground, kAxes, 1, 0, 0, static_cast<PLINT>(text.size()), opts.data(), 0.8, 0.7, 2.0,
               0.0, text_colours.data(), text.data(), nullptr, nullptr, nullptr, nullptr, colours.data(), styles.data(),
               widths.data(), nullptr, nullptr, nullptr, nullptr);
    }
  }
  plend1();
}

}  // namespace

std::vector<std::string> write_plots(const RunData& d, const std::string& dir, int /*width*/, int /*height*/) {
  check_device();
  const Model& m = d.assembly->model;
  const sim::Recording& r = d.recording;
  std::vector<int> joints;  // independent scalar joints, in Model::joints (Recording) order
  for (size_t j = 0; j < m.joints.size(); ++j)
    if (m.joints[j].iv >= 0 && m.joints[j].nq == 1) joints.push_back(static_cast<int>(j));
  if (joints.empty() || r.t.empty()) return {};
  const size_t n = r.t.size();
  std::vector<std::string> files;
  // `what` is the quantity; `rev`, `pri` its unit for revolute and prismatic joints.
  auto make = [&](const char* file, const char* what, const char* rev, const char* pri, bool planned, auto fill) {
    std::vector<Series> series(joints.size());
    std::vector<std::string> titles;
    for (size_t p = 0; p < joints.size(); ++p) {
      const JointInfo& j = m.joints[joints[p]];
      fill(joints[p], series[p]);
      titles.push_back(r.joints[joints[p]] + ": " + what + " [" + (j.type == JointType::Prismatic ? pri : rev) + "]");
    }
    figure((std::filesystem::path(dir) / file).string(), what, titles, r.t, series, planned);
    files.push_back(file);
  };
  make("joint_positions.png", "position", "rad", "m", true, [&](int j, Series& s) {
    for (size_t k = 0; k < n; ++k) {
      s.planned.push_back(r.qref[k][j]);
      s.simulated.push_back(r.q[k][j]);
    }
  });
  make("joint_velocities.png", "velocity", "rad/s", "m/s", true, [&](int j, Series& s) {
    for (size_t k = 0; k < n; ++k) {
      s.planned.push_back(d.qd_plan[k][j]);
      s.simulated.push_back(r.qd[k][j]);
    }
    const double v = m.joints[j].velocity;
    if (std::isfinite(v)) s.lower = -v, s.upper = v;
  });
  make("joint_torques.png", "torque", "N m", "N", true, [&](int j, Series& s) {
    const int iv = m.joints[j].iv;
    for (size_t k = 0; k < n; ++k) {
      s.planned.push_back(d.tau_plan[k][iv]);
      s.simulated.push_back(r.tau[k][j]);
    }
    const double e = m.joints[j].effort;
    if (std::isfinite(e)) s.lower = -e, s.upper = e;
  });
  make("tracking_error.png", "tracking error", "rad", "m", false, [&](int j, Series& s) {
    for (size_t k = 0; k < n; ++k) s.simulated.push_back(r.q[k][j] - r.qref[k][j]);
  });
  return files;
}

// A scatter of points with reference curves on equal axes: the side view of a workspace
// (library.hpp). The same device and palette as the run's figures.
void write_scatter_plot(const std::string& path, const std::string& title, const std::string& x_label,
                        const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y,
                        const std::vector<ScatterCurve>& curves) {
  check_device();
  double x0 = kInf, x1 = -kInf, y0 = kInf, y1 = -kInf;
  auto extend = [&](const std::vector<double>& xs, const std::vector<double>& ys) {
    for (size_t i = 0; i < xs.size() && i < ys.size(); ++i) {
      if (!std::isfinite(xs[i]) || !std::isfinite(ys[i])) continue;
      x0 = std::min(x0, xs[i]), x1 = std::max(x1, xs[i]);
      y0 = std::min(y0, ys[i]), y1 = std::max(y1, ys[i]);
    }
  };
  extend(x, y);
  for (const ScatterCurve& c : curves) extend(c.x, c.y);
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  const double pad = 0.05 * std::max(x1 - x0, y1 - y0) + 1e-6;
  PLINT stream = 0;
  plmkstrm(&stream);
  plsdev("pngcairo");
  plsfnam(path.c_str());
  plspage(0, 0, 720, 640, 0, 0);
  plscmap0n(16);
  plscol0(kBackground, 255, 255, 255);
  plscol0(kAxes, 30, 30, 30);
  plscol0(kPlanned, 31, 119, 180);
  plscol0(kSimulated, 214, 39, 40);
  plscol0(kLimit, 110, 110, 110);
  plscol0(kGrid, 215, 215, 215);
  plinit();
  plschr(0, 0.9);
  pladv(0);
  // Equal scales on both axes: a circle of reach stays a circle.
  plvpas(0.1, 0.95, 0.1, 0.9, (y1 - y0 + 2 * pad) / (x1 - x0 + 2 * pad));
  plwind(x0 - pad, x1 + pad, y0 - pad, y1 + pad);
  plcol0(kGrid);
  plwidth(0.5);
  plbox("g", 0, 0, "g", 0, 0);
  plcol0(kAxes);
  plwidth(1);
  plbox("bcnst", 0, 0, "bcnstv", 0, 0);
  pllab(x_label.c_str(), y_label.c_str(), title.c_str());
  plcol0(kPlanned);
  plssym(0, 0.35);
  const PLINT n = static_cast<PLINT>(std::min(x.size(), y.size()));
  if (n > 0) plpoin(n, x.data(), y.data(), 17);
  std::vector<const char*> text;
  std::vector<PLINT> opts, colours, styles, text_colours;
  std::vector<PLFLT> widths;
  for (const ScatterCurve& c : curves) {
    const int colour = c.dashed ? kLimit : kSimulated;
    plcol0(colour);
    pllsty(c.dashed ? 2 : 1);
    plwidth(2);
    if (c.x.size() > 1) plline(static_cast<PLINT>(c.x.size()), c.x.data(), c.y.data());
    pllsty(1);
    if (c.label.empty()) continue;  // a second line of the same reference
    text.push_back(c.label.c_str());
    opts.push_back(PL_LEGEND_LINE);
    colours.push_back(colour);
    styles.push_back(c.dashed ? 2 : 1);
    widths.push_back(2);
    text_colours.push_back(kAxes);
  }
  if (!text.empty()) {
    PLFLT w = 0, h = 0;
    pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, PL_POSITION_TOP | PL_POSITION_RIGHT | PL_POSITION_INSIDE,
             0.01, 0.01, 0.12, kBackground, kAxes, 1, 0, 0, static_cast<PLINT>(text.size()), opts.data(), 0.8, 0.7, 2.0,
             0.0, text_colours.data(), text.data(), nullptr, nullptr, nullptr, nullptr, colours.data(), styles.data(),
             widths.data(), nullptr, nullptr, nullptr, nullptr);
  }
  plend1();
  if (!std::filesystem::exists(path)) throw Error(path + ": the plot could not be written");
}

}  // namespace klimt::run
