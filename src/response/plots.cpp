// Plots of a response test with PLplot's pngcairo device: the Bode diagram with the modes marked,
// the time response with rise, overshoot and settling marked, the modes over a sweep.
#include "response/plots.hpp"

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "klimt/error.hpp"

namespace klimt::response::detail {
namespace {

enum Colour { kWhite = 0, kInk = 1, kMeasured = 2, kModel = 3, kDiscrete = 4, kMark = 5, kGrid = 6, kFaint = 7 };

// One PNG of `nx` x `ny` panels; plend1() in the destructor finishes the file.
struct Figure {
  Figure(const std::string& path, int width, int height, int nx, int ny) {
    PLINT stream = 0;
    plmkstrm(&stream);
    plsdev("pngcairo");
    plsfnam(path.c_str());
    plspage(0, 0, width, height, 0, 0);
    plscmap0n(16);
    plscol0(kWhite, 255, 255, 255);
    plscol0(kInk, 30, 30, 30);
    plscol0(kMeasured, 214, 39, 40);
    plscol0(kModel, 31, 119, 180);
    plscol0(kDiscrete, 44, 160, 44);
    plscol0(kMark, 148, 103, 189);
    plscol0(kGrid, 215, 215, 215);
    plscol0(kFaint, 150, 150, 150);
    plssub(nx, ny);
    plinit();
    plschr(0, 0.85);
  }
  ~Figure() { plend1(); }
  Figure(const Figure&) = delete;
  Figure& operator=(const Figure&) = delete;
};

// A panel with axes (x logarithmic when `logx`: x values are log10 of the data).
void panel(double x0, double x1, double y0, double y1, bool logx, const std::string& xlabel, const std::string& ylabel,
           const std::string& title) {
  if (!(y1 > y0)) y0 -= 1, y1 += 1;
  const double pad = 0.06 * (y1 - y0);
  pladv(0);
  plvsta();
  plwind(x0, x1, y0 - pad, y1 + pad);
  plcol0(kGrid);
  plwidth(0.5);
  plbox(logx ? "gl" : "g", 0, 0, "g", 0, 0);
  plcol0(kInk);
  plwidth(1);
  plbox(logx ? "bcnstl" : "bcnst", 0, 0, "bcnstv", 0, 0);
  pllab(xlabel.c_str(), ylabel.c_str(), title.c_str());
}

void line(const std::vector<double>& x, const std::vector<double>& y, int colour, double width, int style = 1) {
  if (x.size() < 2) return;
  plcol0(colour);
  plwidth(width);
  pllsty(style);
  plline(static_cast<PLINT>(x.size()), x.data(), y.data());
  pllsty(1);
}

void vline(double x, double y0, double y1, int colour, int style) {
  const double xs[2] = {x, x}, ys[2] = {y0, y1};
  plcol0(colour);
  plwidth(1);
  pllsty(style);
  plline(2, xs, ys);
  pllsty(1);
}

void hline(double x0, double x1, double y, int colour, int style) {
  const double xs[2] = {x0, x1}, ys[2] = {y, y};
  plcol0(colour);
  plwidth(1);
  pllsty(style);
  plline(2, xs, ys);
  pllsty(1);
}

void legend(const std::vector<std::pair<std::string, int>>& entries, const std::vector<int>& styles) {
  std::vector<const char*> text;
  std::vector<PLINT> opts, colours, lstyles, text_colours;
  std::vector<PLFLT> widths;
  for (size_t i = 0; i < entries.size(); ++i) {
    text.push_back(entries[i].first.c_str());
    opts.push_back(PL_LEGEND_LINE);
    colours.push_back(entries[i].second);
    lstyles.push_back(styles[i]);
    widths.push_back(1.5);
    text_colours.push_back(kInk);
  }
  PLFLT w = 0, h = 0;
  pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, PL_POSITION_BOTTOM | PL_POSITION_LEFT | PL_POSITION_INSIDE,
           0.01, 0.01, 0.1, kWhite, kInk, 1, 0, 0, static_cast<PLINT>(text.size()), opts.data(), 0.8, 0.7, 2.0, 0.0,
           text_colours.data(), text.data(), nullptr, nullptr, nullptr, nullptr, colours.data(), lstyles.data(),
           widths.data(), nullptr, nullptr, nullptr, nullptr);
}

std::pair<double, double> range(const std::vector<const std::vector<double>*>& series) {
  double lo = kInf, hi = -kInf;
  for (const auto* s : series)
    for (double v : *s)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!std::isfinite(lo)) return {-1, 1};
  if (hi - lo < 1e-12) lo -= 1e-6, hi += 1e-6;
  return {lo, hi};
}

std::string hz(double f) {
  char b[32];
  std::snprintf(b, sizeof b, f < 10 ? "%.2f Hz" : "%.1f Hz", f);
  return b;
}

void bode(const Result& r, const std::string& path) {
  const std::vector<FrequencyPoint>& pts = r.frequency->points;
  std::vector<double> lf, mag, ph, cm, cp, dm, dp;
  for (const FrequencyPoint& p : pts) {
    lf.push_back(std::log10(p.f_hz));
    mag.push_back(p.magnitude_db);
    ph.push_back(p.phase_deg);
  }
  // The models on a fine grid over the same band, phases unwrapped the same way.
  std::vector<double> mf;
  const double a = lf.front(), b = lf.size() > 1 ? lf.back() : lf.front() + 1;
  for (int k = 0; k <= 600; ++k) {
    const double x = a + (b - a) * k / 600.0, f = std::pow(10.0, x);
    mf.push_back(x);
    const std::complex<double> c = frequency_response(r.linear, f, false), d = frequency_response(r.linear, f, true);
    cm.push_back(20 * std::log10(std::abs(c)));
    dm.push_back(20 * std::log10(std::abs(d)));
    cp.push_back(std::arg(c) * 180 / M_PI);
    dp.push_back(std::arg(d) * 180 / M_PI);
  }
  for (std::vector<double>* p : {&cp, &dp})
    for (size_t i = 1; i < p->size(); ++i) {
      while ((*p)[i] - (*p)[i - 1] > 180) (*p)[i] -= 360;
      while ((*p)[i] - (*p)[i - 1] < -180) (*p)[i] += 360;
    }
  // Start the model's phase in the same turn as the estimate's.
  if (!ph.empty()) {
    const double shift = 360 * std::round((ph.front() - cp.front()) / 360);
    for (double& v : cp) v += shift;
    for (double& v : dp) v += shift;
  }
  Figure fig(path, 1100, 900, 1, 2);
  const std::string what = r.options.joint.empty() ? "TCP '" + r.options.tcp + "' " + to_string(r.options.direction)
                                                   : "joint '" + r.options.joint + "'";
  auto [m0, m1] = range({&mag, &cm});
  m0 = std::max(m0, m1 - 120);
  panel(a, b, m0, m1, true, "", "magnitude [dB]",
        r.model_name + ": " + what + ", " + to_string(r.options.input) + " input, " + to_string(r.options.excitation));
  line(mf, cm, kModel, 2.0);
  line(mf, dm, kDiscrete, 1.0, 2);
  line(lf, mag, kMeasured, 1.3);
  // The modes (labels stepped down where they would overlap), and the resonances of the estimate.
  double last_label = -1e9;
  int row = 0;
  for (const Mode& m : r.modes)
    if (m.f_hz > 0 && std::log10(m.f_hz) >= a && std::log10(m.f_hz) <= b) {
      const double x = std::log10(m.f_hz);
      vline(x, m0 - 0.06 * (m1 - m0), m1 + 0.06 * (m1 - m0), kMark, 3);
      row = x - last_label < 0.09 * (b - a) ? (row + 1) % 5 : 0;
      last_label = row == 0 ? x : last_label;
      plcol0(kMark);
      plptex(x, m1 - (0.04 + 0.06 * row) * (m1 - m0), 1, 0, -0.05, hz(m.f_hz).c_str());
    }
  // Peaks as circles, dips (antiresonances) as triangles.
  for (const auto& [peaks, glyph] : {std::pair{&r.resonances, 4}, std::pair{&r.dips, 7}})
    for (const Peak& p : *peaks) {
      const double x = std::log10(p.f_hz), y = p.magnitude_db;
      plcol0(kMeasured);
      plpoin(1, &x, &y, glyph);
    }
  legend({{"simulated (Bullet)", kMeasured}, {"linearised, continuous", kModel}, {"linearised, discrete", kDiscrete},
          {"modes", kMark}},
         {1, 1, 2, 3});
  auto [p0, p1] = range({&ph, &cp});
  panel(a, b, p0, p1, true, "frequency [Hz]", "phase [deg]", "");
  line(mf, cp, kModel, 2.0);
  line(mf, dp, kDiscrete, 1.0, 2);
  line(lf, ph, kMeasured, 1.3);
  for (const Mode& m : r.modes)
    if (m.f_hz > 0 && std::log10(m.f_hz) >= a && std::log10(m.f_hz) <= b)
      vline(std::log10(m.f_hz), p0 - 0.06 * (p1 - p0), p1 + 0.06 * (p1 - p0), kMark, 3);
}

void time_response(const Result& r, const std::string& path) {
  const std::vector<double>& t = r.t;
  Figure fig(path, 1100, 1000, 1, 3);
  const double t0 = t.front(), t1 = t.back();
  auto [u0, u1] = range({&r.u});
  panel(t0, t1, u0, u1, false, "", "excitation", r.model_name + ": " + to_string(r.options.excitation) + " (" + to_string(r.options.input) + ")");
  line(t, r.u, kModel, 1.2);
  // The output, with the step's marks.
  auto [y0, y1] = range({&r.y, &r.y_unshaped});
  const std::string unit = r.options.joint.empty() ? (r.options.direction < Direction::Rx ? "m" : "rad") : "rad or m";
  panel(t0, t1, y0, y1, false, "", "output [" + unit + "]", r.y_unshaped.empty() ? "" : "input-shaped (red) and unshaped (grey)");
  if (!r.y_unshaped.empty()) line(t, r.y_unshaped, kFaint, 1.0);
  line(t, r.y, kMeasured, 1.4);
  if (r.step && std::isfinite(r.step->final)) {
    const StepMetrics& s = *r.step;
    const double ts = r.options.excitation.start, change = s.final - s.from;
    hline(t0, t1, s.final, kFaint, 2);
    hline(ts, t1, s.final + 0.02 * change, kMark, 3);
    hline(ts, t1, s.final - 0.02 * change, kMark, 3);
    // Rise: where the output crosses 10 % and 90 % of the change.
    for (double level : {0.1, 0.9})
      for (size_t k = 1; k < t.size(); ++k)
        if (t[k] > ts && (r.y[k] - s.from) / change >= level) {
          vline(t[k], y0, y1, kDiscrete, 2);
          break;
        }
    if (s.peak_time) {
      const double x = ts + *s.peak_time, y = s.final + (s.overshoot ? *s.overshoot / 100 * change : 0.0);
      plcol0(kMark);
      plpoin(1, &x, &y, 4);
      char b[64];
      std::snprintf(b, sizeof b, "overshoot %.1f %%", s.overshoot ? *s.overshoot : 0.0);
      plptex(x, y, 1, 0, -0.1, b);
    }
    if (s.settling_time) {
      vline(ts + *s.settling_time, y0, y1, kMark, 1);
      char b[64];
      std::snprintf(b, sizeof b, "settled (2 %%) %.3f s", *s.settling_time);
      plcol0(kMark);
      plptex(ts + *s.settling_time, y0 + 0.15 * (y1 - y0), 1, 0, -0.05, b);
    }
  }
  // The TCP's displacement from its rest (the residual vibration's measure).
  std::vector<double> d;
  for (const Eigen::Vector3d& p : r.tcp) d.push_back(p.norm() * 1e3);
  auto [d0, d1] = range({&d});
  panel(t0, t1, 0, d1, false, "t [s]", "|TCP displacement| [mm]", "TCP '" + r.tcp_frame + "'");
  line(t, d, kModel, 1.2);
  if (r.residual) vline(r.residual->t_stop, 0, d1, kMark, 2);
  (void)d0;
}

void modes_sweep(const Result& r, const std::vector<SweepPoint>& sweep, const std::string& path) {
  const bool by_payload = sweep.size() > 1 && sweep.front().payload != sweep.back().payload;
  std::vector<double> x;
  for (size_t i = 0; i < sweep.size(); ++i) x.push_back(by_payload ? sweep[i].payload : static_cast<double>(i + 1));
  size_t count = 0;
  for (const SweepPoint& p : sweep) count = std::max(count, p.modes.size());
  count = std::min<size_t>(count, 6);
  std::vector<std::vector<double>> f(count);
  for (const SweepPoint& p : sweep)
    for (size_t k = 0; k < count; ++k) f[k].push_back(k < p.modes.size() ? p.modes[k].f_hz : std::nan(""));
  std::vector<const std::vector<double>*> all;
  for (const auto& s : f) all.push_back(&s);
  auto [f0, f1] = range(all);
  Figure fig(path, 1000, 650, 1, 1);
  const double x0 = x.front(), x1 = x.size() > 1 ? x.back() : x.front() + 1;
  panel(x0, x1, 0, f1, false, by_payload ? "payload [kg]" : "operating point", "mode frequency [Hz]",
        r.model_name + ": modes over the sweep");
  const int colours[] = {kMeasured, kModel, kDiscrete, kMark, kInk, kFaint};
  for (size_t k = 0; k < count; ++k) {
    line(x, f[k], colours[k], 1.6);
    plcol0(colours[k]);
    plpoin(static_cast<PLINT>(x.size()), x.data(), f[k].data(), 17);
  }
  (void)f0;
}

bool has_device() {
  static bool ok = [] {
    std::vector<const char*> m(64), d(64);
    const char** menu = m.data();
    const char** names = d.data();
    int n = 64;
    plgDevs(&menu, &names, &n);
    for (int i = 0; i < n; ++i)
      if (names[i] && std::strcmp(names[i], "pngcairo") == 0) return true;
    return false;
  }();
  return ok;
}

}  // namespace

std::vector<std::string> write_plots(const Result& r, const std::vector<SweepPoint>& sweep, const std::string& dir) {
  if (!has_device()) throw Error("plots: PLplot has no pngcairo device (install plplot-driver-cairo)");
  std::vector<std::string> files;
  const std::filesystem::path d(dir);
  if (r.frequency && r.frequency->points.size() >= 2) {
    bode(r, (d / "bode.png").string());
    files.push_back("bode.png");
  }
  if (r.t.size() >= 2) {
    time_response(r, (d / "time_response.png").string());
    files.push_back("time_response.png");
  }
  if (sweep.size() >= 2) {
    modes_sweep(r, sweep, (d / "modes_sweep.png").string());
    files.push_back("modes_sweep.png");
  }
  return files;
}

}  // namespace klimt::response::detail
