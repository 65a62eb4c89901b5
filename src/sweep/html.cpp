// report.html of a run and of a sweep: a ranked, sortable table, charts of the metrics over the
// varied values (SVG drawn here, so the page needs no charting library and no network), per
// variant its plots, video and files, and the definitions (sweep file, base scene).
#include "sweep/html.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "klimt/io.hpp"
#include "sweep/internal.hpp"

namespace klimt::sweep {

namespace fs = std::filesystem;
using nlohmann::json;

namespace html {

std::string escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

const char* kStyle = R"CSS(
:root{--fg:#1d2330;--muted:#5d6678;--line:#d9dee8;--bg:#f6f7fa;--card:#fff;--accent:#d9661c;--ok:#1f8a4c;--bad:#c0392b}
*{box-sizing:border-box}body{margin:0;font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;color:var(--fg);background:var(--bg)}
header{background:#1d2330;color:#fff;padding:18px 28px}header h1{margin:0 0 4px;font-size:22px}header p{margin:0;color:#c6cbd6}
main{padding:18px 28px;max-width:1500px}section{background:var(--card);border:1px solid var(--line);border-radius:8px;padding:14px 18px;margin:0 0 18px}
h2{font-size:17px;margin:0 0 10px}h3{font-size:14px;margin:14px 0 6px}
table{border-collapse:collapse;width:100%;font-variant-numeric:tabular-nums}th,td{padding:4px 8px;border-bottom:1px solid var(--line);text-align:right;white-space:nowrap}
th{background:#eef1f6;cursor:pointer;user-select:none;position:sticky;top:0}th.text,td.text{text-align:left}th:after{content:" \2195";color:#9aa3b5}
th.asc:after{content:" \2191";color:var(--fg)}th.desc:after{content:" \2193";color:var(--fg)}tr:hover td{background:#fff6ee}
td.err{white-space:normal;color:var(--bad);text-align:left;max-width:420px}.ok{color:var(--ok);font-weight:600}.failed,.crashed{color:var(--bad);font-weight:600}
.best td{background:#fff1e4}.charts{display:flex;flex-wrap:wrap;gap:12px}.charts svg{background:#fff;border:1px solid var(--line);border-radius:6px}
pre{background:#f1f3f7;padding:10px;overflow:auto;max-height:420px;font-size:12px;border-radius:6px}
details{border-top:1px solid var(--line);padding:6px 0}summary{cursor:pointer;font-weight:600}.plots{display:flex;flex-wrap:wrap;gap:8px;margin:8px 0}
.plots img{width:360px;border:1px solid var(--line);border-radius:4px}video{max-width:640px;width:100%;border-radius:4px;background:#000}
.keyframes{display:flex;flex-wrap:wrap;gap:6px;margin:8px 0}.keyframes img{width:240px;height:auto;border:1px solid var(--line);border-radius:4px}
.replays{display:flex;flex-wrap:wrap;gap:14px}.replays figure{margin:0;flex:1 1 460px}model-viewer{display:block;width:100%;height:380px;background:#eef1f6;border:1px solid var(--line);border-radius:6px}
.wide{overflow-x:auto}.kv td{text-align:left}.kv td:first-child{color:var(--muted);width:220px}a{color:#1b5fa8}.muted{color:var(--muted)}
)CSS";

// Click a header to sort by that column (numbers by their data-v, text by its text).
const char* kScript = R"JS(
document.querySelectorAll('table.sortable').forEach(function(t){
  t.querySelectorAll('th').forEach(function(th,i){
    th.addEventListener('click',function(){
      var asc=!th.classList.contains('asc');
      t.querySelectorAll('th').forEach(function(h){h.classList.remove('asc','desc');});
      th.classList.add(asc?'asc':'desc');
      var body=t.tBodies[0],rows=Array.prototype.slice.call(body.rows);
      rows.sort(function(a,b){
        var x=a.cells[i].getAttribute('data-v'),y=b.cells[i].getAttribute('data-v');
        var nx=parseFloat(x),ny=parseFloat(y),ex=(x===null||x===''),ey=(y===null||y==='');
        if(ex||ey)return ex===ey?0:(ex?1:-1);
        var c=(!isNaN(nx)&&!isNaN(ny))?nx-ny:String(x).localeCompare(String(y));
        return asc?c:-c;});
      rows.forEach(function(r){body.appendChild(r);});
    });
  });
});
)JS";

std::string page(const std::string& title, const std::string& subtitle, const std::string& body, const std::string& tail = "") {
  return "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
         "<meta name=\"viewport\" content=\"width=device-width,initial-scale=1\">"
         "<link rel=\"icon\" href=\"data:,\"><title>" +
         escape(title) + "</title><style>" + kStyle + "</style></head>\n<body><header><h1>" + escape(title) + "</h1><p>" +
         subtitle + "</p></header><main>\n" + body + "</main><script>" + kScript + "</script>" + tail + "</body></html>\n";
}

std::string fmt(double v, int digits = 4) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream o;
  o.precision(digits);
  o << v;
  return o.str();
}

// A cell: shown text, and the value the sort uses.
std::string cell(const json& v, bool text = false) {
  std::string shown, key;
  if (v.is_null()) {
    shown = "–";
  } else if (v.is_boolean()) {
    shown = v.get<bool>() ? "yes" : "no";
    key = v.get<bool>() ? "1" : "0";
  } else if (v.is_number()) {
    shown = fmt(v.get<double>());
    key = fmt(v.get<double>(), 17);
  } else if (v.is_string()) {
    shown = key = v.get<std::string>();
  } else {
    shown = key = v.dump();
  }
  return std::string("<td") + (text ? " class=\"text\"" : "") + " data-v=\"" + escape(key) + "\">" + escape(shown) + "</td>";
}

std::string shown(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

std::optional<double> number(const json& v) {
  if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;
  if (v.is_number()) return v.get<double>();
  return std::nullopt;
}

// ---- Charts: small SVGs -------------------------------------------------------------------

const char* kColours[] = {"#d9661c", "#1b5fa8", "#1f8a4c", "#8e44ad", "#c0392b", "#16a085", "#7f8c8d", "#b7950b"};

std::vector<double> ticks(double lo, double hi) {
  if (!(hi > lo)) {
    lo -= 0.5 * (std::abs(lo) + 1e-9);
    hi += 0.5 * (std::abs(hi) + 1e-9);
  }
  const double raw = (hi - lo) / 4, mag = std::pow(10, std::floor(std::log10(raw)));
  double step = mag;
  for (double f : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (f * mag >= raw) {
      step = f * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::floor(lo / step) * step; v <= hi + step * 0.5; v += step) t.push_back(std::abs(v) < step * 1e-9 ? 0 : v);
  return t;
}

struct Series {
  std::string name;
  std::vector<std::pair<double, double>> points;
};

struct Frame {
  double x0, x1, y0, y1;
  static constexpr double W = 380, H = 250, L = 62, R = 14, T = 30, B = 46;
  double px(double x) const { return L + (x - x0) / (x1 - x0) * (W - L - R); }
  double py(double y) const { return H - B - (y - y0) / (y1 - y0) * (H - T - B); }
};

std::string svg_open(const std::string& title) {
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Frame::W << "\" height=\"" << Frame::H << "\" viewBox=\"0 0 "
    << Frame::W << " " << Frame::H << "\" role=\"img\"><title>" << escape(title) << "</title>"
    << "<text x=\"" << Frame::W / 2 << "\" y=\"18\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"600\">" << escape(title) << "</text>";
  return s.str();
}

// Axes with ticks on y (and on x unless `categories`), labels.
std::string axes(const Frame& f, const std::vector<double>& yt, const std::vector<double>* xt, const std::string& xlabel,
                 const std::string& ylabel) {
  std::ostringstream s;
  for (double y : yt) {
    s << "<line x1=\"" << Frame::L << "\" x2=\"" << Frame::W - Frame::R << "\" y1=\"" << f.py(y) << "\" y2=\"" << f.py(y)
      << "\" stroke=\"#e4e8ef\"/><text x=\"" << Frame::L - 5 << "\" y=\"" << f.py(y) + 4
      << "\" text-anchor=\"end\" font-size=\"10\" fill=\"#5d6678\">" << fmt(y, 3) << "</text>";
  }
  if (xt)
    for (double x : *xt)
      s << "<text x=\"" << f.px(x) << "\" y=\"" << Frame::H - Frame::B + 14 << "\" text-anchor=\"middle\" font-size=\"10\" fill=\"#5d6678\">"
        << fmt(x, 3) << "</text>";
  s << "<line x1=\"" << Frame::L << "\" x2=\"" << Frame::W - Frame::R << "\" y1=\"" << Frame::H - Frame::B << "\" y2=\""
    << Frame::H - Frame::B << "\" stroke=\"#5d6678\"/>";
  s << "<text x=\"" << (Frame::L + Frame::W - Frame::R) / 2 << "\" y=\"" << Frame::H - 8 << "\" text-anchor=\"middle\" font-size=\"11\">"
    << escape(xlabel) << "</text>";
  s << "<text transform=\"translate(13," << (Frame::T + Frame::H - Frame::B) / 2
    << ") rotate(-90)\" text-anchor=\"middle\" font-size=\"11\">" << escape(ylabel) << "</text>";
  return s.str();
}

// A scatter of y over x, one colour (and a connecting line) per series.
std::string scatter(const std::string& title, const std::string& xlabel, const std::string& ylabel, const std::vector<Series>& series) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const Series& s : series)
    for (auto [x, y] : s.points) {
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  if (!std::isfinite(x0)) return "";
  const std::vector<double> xt = ticks(x0, x1), yt = ticks(std::min(0.0, y0), y1);
  Frame f{xt.front(), xt.back(), yt.front(), yt.back()};
  std::ostringstream s;
  s << svg_open(title) << axes(f, yt, &xt, xlabel, ylabel);
  for (size_t k = 0; k < series.size(); ++k) {
    const char* c = kColours[k % 8];
    std::vector<std::pair<double, double>> p = series[k].points;
    std::sort(p.begin(), p.end());
    if (p.size() > 1) {
      s << "<polyline fill=\"none\" stroke=\"" << c << "\" stroke-width=\"1.5\" points=\"";
      for (auto [x, y] : p) s << f.px(x) << "," << f.py(y) << " ";
      s << "\"/>";
    }
    for (auto [x, y] : p) s << "<circle cx=\"" << f.px(x) << "\" cy=\"" << f.py(y) << "\" r=\"3.5\" fill=\"" << c << "\"/>";
    if (!series[k].name.empty())
      s << "<text x=\"" << Frame::W - Frame::R - 4 << "\" y=\"" << Frame::T + 12 + 13 * k << "\" text-anchor=\"end\" font-size=\"10\" fill=\""
        << c << "\">" << escape(series[k].name) << "</text>";
  }
  return s.str() + "</svg>";
}

// Bars of one value per variant (failed ones marked ×).
std::string bars(const std::string& title, const std::string& ylabel, const std::vector<std::pair<std::string, std::optional<double>>>& items,
                 const std::string& best) {
  double y0 = 0, y1 = -INFINITY;
  for (const auto& [id, v] : items)
    if (v) y0 = std::min(y0, *v), y1 = std::max(y1, *v);
  if (!std::isfinite(y1)) return "";
  const std::vector<double> yt = ticks(y0, y1);
  Frame f{0, static_cast<double>(items.size()), yt.front(), yt.back()};
  std::ostringstream s;
  s << svg_open(title) << axes(f, yt, nullptr, "variant", ylabel);
  const double w = (f.px(1) - f.px(0)) * 0.7;
  const size_t label_every = std::max<size_t>(1, items.size() / 16);
  for (size_t k = 0; k < items.size(); ++k) {
    const double cx = f.px(static_cast<double>(k) + 0.5);
    if (items[k].second) {
      const double top = f.py(std::max(*items[k].second, f.y0 > 0 ? f.y0 : 0.0)), base = f.py(f.y0 > 0 ? f.y0 : 0.0);
      s << "<rect x=\"" << cx - w / 2 << "\" y=\"" << std::min(top, base) << "\" width=\"" << w << "\" height=\""
        << std::max(0.5, std::abs(base - top)) << "\" fill=\"" << (items[k].first == best ? "#d9661c" : "#7a9cc6") << "\"><title>"
        << escape(items[k].first) << ": " << fmt(*items[k].second) << "</title></rect>";
    } else {
      s << "<text x=\"" << cx << "\" y=\"" << Frame::H - Frame::B - 4 << "\" text-anchor=\"middle\" font-size=\"11\" fill=\"#c0392b\">×</text>";
    }
    if (k % label_every == 0)
      s << "<text x=\"" << cx << "\" y=\"" << Frame::H - Frame::B + 13 << "\" text-anchor=\"middle\" font-size=\"9\" fill=\"#5d6678\">"
        << escape(items[k].first) << "</text>";
  }
  return s.str() + "</svg>";
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool is_plot(const std::string& f) { return f.size() > 4 && f.compare(f.size() - 4, 4, ".png") == 0 && f.find('/') == std::string::npos; }
bool is_keyframe(const std::string& f) { return f.rfind("keyframes/", 0) == 0; }

// Links and pictures of one run's folder (`prefix` in front of every file name).
std::string run_files(const std::string& prefix, const std::vector<std::string>& files) {
  std::ostringstream s;
  s << "<p>";
  for (const std::string& f : files)
    if (!is_plot(f) && !is_keyframe(f)) s << "<a href=\"" << escape(prefix + f) << "\">" << escape(f) << "</a> &nbsp; ";
  s << "</p>";
  // Key frames: the start, each grasp's close and open, the end (keyframes/NN.png).
  bool any = false;
  for (const std::string& f : files)
    if (is_keyframe(f)) {
      if (!any) s << "<div class=\"keyframes\">";
      any = true;
      s << "<a href=\"" << escape(prefix + f) << "\"><img alt=\"key frame " << escape(f) << "\" width=\"320\" height=\"240\" src=\""
        << escape(prefix + f) << "\"></a>";
    }
  if (any) s << "</div>";
  for (const std::string& f : files)
    if (f == "video.mp4")
      s << "<video controls preload=\"metadata\" src=\"" << escape(prefix + f) << "\"></video>";
  s << "<div class=\"plots\">";
  for (const std::string& f : files)
    if (is_plot(f))
      s << "<a href=\"" << escape(prefix + f) << "\"><img loading=\"lazy\" alt=\"" << escape(f) << "\" src=\"" << escape(prefix + f) << "\"></a>";
  s << "</div>";
  return s.str();
}

}  // namespace

std::string run_page(const std::string& report_json, const std::string& scene_text, const std::vector<std::string>& files) {
  const json r = json::parse(report_json);
  std::ostringstream b;
  auto row = [&](const std::string& k, const json& v) { b << "<tr><td>" << escape(k) << "</td>" << cell(v, true) << "</tr>"; };
  b << "<section><h2>Summary</h2><table class=\"kv\">";
  row("simulated", r.value("duration", json(nullptr)));
  row("program (cycle time)", r.value("program_duration", json(nullptr)));
  row("wall time", r.value("wall_time", json(nullptr)));
  row("real-time factor", r.value("real_time_factor", json(nullptr)));
  row("controller", r.value("controller", json(nullptr)));
  row("grasp success", r.value("grasp_success", json(nullptr)));
  const json overall = r.value("overall", json::object());
  row("max tracking error", overall.value("max_tracking_error", json(nullptr)));
  row("peak torque ratio", overall.value("max_torque_ratio", json(nullptr)));
  row("torques within limits", overall.value("torque_within_limits", json(nullptr)));
  if (r.contains("energy")) row("actuator energy (J)", r["energy"].value("actuator", json(nullptr)));
  b << "</table></section>";
  b << "<section><h2>Program</h2><table class=\"sortable\" id=\"motions\"><thead><tr><th class=\"text\">entry</th><th class=\"text\">kind</th>"
       "<th class=\"text\">robot</th><th>start</th><th>duration</th><th>max tracking error</th><th>peak torque ratio</th></tr></thead><tbody>";
  for (const json& m : r.value("motions", json::array()))
    b << "<tr>" << cell(m.value("label", json(nullptr)), true) << cell(m.value("kind", json(nullptr)), true)
      << cell(m.value("robot", json(nullptr)), true) << cell(m.value("start", json(nullptr))) << cell(m.value("duration", json(nullptr)))
      << cell(m.value("max_tracking_error", json(nullptr))) << cell(m.value("max_torque_ratio", json(nullptr))) << "</tr>";
  b << "</tbody></table></section>";
  b << "<section><h2>Joints</h2><table class=\"sortable\" id=\"joints\"><thead><tr><th class=\"text\">joint</th><th>max tracking error</th>"
       "<th>max torque</th><th>rms torque</th><th>effort limit</th><th>torque ratio</th></tr></thead><tbody>";
  for (const json& j : overall.value("joints", json::array()))
    b << "<tr>" << cell(j.value("name", json(nullptr)), true) << cell(j.value("max_tracking_error", json(nullptr)))
      << cell(j.value("max_torque", json(nullptr))) << cell(j.value("rms_torque", json(nullptr))) << cell(j.value("effort_limit", json(nullptr)))
      << cell(j.value("torque_ratio", json(nullptr))) << "</tr>";
  b << "</tbody></table></section>";
  if (r.contains("grasps") && !r["grasps"].empty()) {
    b << "<section><h2>Grasps</h2><table class=\"sortable\"><thead><tr><th class=\"text\">object</th><th class=\"text\">robot</th>"
         "<th class=\"text\">mechanism</th><th>held</th><th>max lift</th><th>place error</th><th>success</th></tr></thead><tbody>";
    for (const json& g : r["grasps"])
      b << "<tr>" << cell(g.value("object", json(nullptr)), true) << cell(g.value("robot", json(nullptr)), true)
        << cell(g.value("mechanism", json(nullptr)), true) << cell(g.value("held", json(nullptr))) << cell(g.value("max_lift", json(nullptr)))
        << cell(g.value("place_error", json(nullptr))) << cell(g.value("success", json(nullptr))) << "</tr>";
    b << "</tbody></table></section>";
  }
  b << "<section><h2>Key frames, plots, video and files</h2>" << run_files("", files) << "</section>";
  b << "<section><h2>Scene</h2><pre>" << escape(scene_text) << "</pre></section>";
  const std::string name = r.value("scene", std::string("scene"));
  return page("klimt run: " + name, escape(r.value("source", std::string(""))), b.str());
}

}  // namespace html

namespace detail {

namespace {

// Hands a replay's bytes (base64, from replays/KIND.js) to its model-viewer as a blob URL.
const char* kReplayScript = R"JS(
window.klimtReplay=function(kind,b64){var mv=document.getElementById('replay-'+kind);if(!mv)return;
var s=atob(b64),a=new Uint8Array(s.length);for(var i=0;i<s.length;i++)a[i]=s.charCodeAt(i);
mv.src=URL.createObjectURL(new Blob([a],{type:'model/gltf-binary'}));};
)JS";

std::string base64(const std::string& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned n = static_cast<unsigned char>(bytes[i]) << 16 |
                       (i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) << 8 : 0) |
                       (i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0);
    out += t[n >> 18 & 63];
    out += t[n >> 12 & 63];
    out += i + 1 < bytes.size() ? t[n >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? t[n & 63] : '=';
  }
  return out;
}

// The 3D replays section and the scripts at the end of the page.
std::pair<std::string, std::string> replay_section(const json& results, const std::string& output_dir) {
  const auto replays = replay_variants(results, output_dir);
  if (replays.empty()) return {};
  const bool viewer = fs::exists(fs::path(output_dir) / "model-viewer.min.js");
  std::ostringstream s, tail;
  s << "<section id=\"replays\"><h2>3D replays</h2><div class=\"replays\">";
  for (const auto& [kind, id] : replays) {
    s << "<figure><figcaption><b>" << kind << "</b>: <a href=\"#v-" << id << "\">variant " << id << "</a> &middot; <a href=\"variants/" << id
      << "/replay.glb\">replay.glb</a></figcaption><model-viewer id=\"replay-" << kind << "\" alt=\"3D replay of variant " << id
      << "\" camera-controls autoplay shadow-intensity=\"1\" camera-orbit=\"35deg 70deg auto\"></model-viewer></figure>";
  }
  s << "</div>";
  if (viewer) {
    s << "<p class=\"muted\">Drag to turn, scroll to zoom; the animation is the run at 30 samples a second "
         "(<code>@google/model-viewer</code>, model-viewer.min.js beside this page).</p>";
    tail << "<script>" << kReplayScript << "</script><script src=\"model-viewer.min.js\"></script>";
    for (const auto& [kind, id] : replays)
      if (fs::exists(fs::path(output_dir) / "replays" / (kind + ".js"))) tail << "<script src=\"replays/" << kind << ".js\"></script>";
  } else {
    s << "<p class=\"muted\">The 3D viewer is not installed (scripts/install-deps.sh puts <code>@google/model-viewer</code> "
         "into web/node_modules and the build copies it): open the replay.glb files in any glTF viewer.</p>";
  }
  s << "</section>";
  return {s.str(), tail.str()};
}

}  // namespace

std::vector<std::pair<std::string, std::string>> replay_variants(const json& results, const std::string& output_dir) {
  const json* best = nullptr;
  const json* worst = nullptr;
  for (const json& v : results["variants"]) {
    if (!v["rank"].is_number() || !fs::exists(fs::path(output_dir) / "variants" / v["id"].get<std::string>() / "replay.glb")) continue;
    if (!best || v["rank"].get<int>() < (*best)["rank"].get<int>()) best = &v;
    if (!worst || v["rank"].get<int>() > (*worst)["rank"].get<int>()) worst = &v;
  }
  std::vector<std::pair<std::string, std::string>> out;
  if (best) out.emplace_back("best", (*best)["id"].get<std::string>());
  if (worst && worst != best) out.emplace_back("worst", (*worst)["id"].get<std::string>());
  return out;
}

void write_replay_assets(const json& results, const std::string& output_dir, const std::string& viewer_js) {
  const fs::path dir(output_dir);
  std::error_code ec;
  if (!viewer_js.empty() && fs::exists(viewer_js, ec))
    write_file_atomically((dir / "model-viewer.min.js").string(), html::read_file(viewer_js));
  const auto replays = replay_variants(results, output_dir);
  if (!replays.empty()) fs::create_directories(dir / "replays");
  for (const auto& [kind, id] : replays)
    write_file_atomically((dir / "replays" / (kind + ".js")).string(),
                          "klimtReplay(\"" + kind + "\",\"" + base64(html::read_file(dir / "variants" / id / "replay.glb")) + "\");\n");
}

std::string sweep_report_html(const Sweep& sweep, const json& results, const std::string& scene_text, const std::string& output_dir) {
  using namespace html;
  const json& variants = results["variants"];
  std::vector<const json*> order;  // ranked first, then the others by index
  for (const json& v : variants) order.push_back(&v);
  std::stable_sort(order.begin(), order.end(), [](const json* a, const json* b) {
    const bool ra = (*a)["rank"].is_number(), rb = (*b)["rank"].is_number();
    if (ra != rb) return ra;
    return ra ? (*a)["rank"].get<int>() < (*b)["rank"].get<int>() : (*a)["index"].get<int>() < (*b)["index"].get<int>();
  });
  const std::string best = !order.empty() && (*order.front())["rank"].is_number() ? (*order.front())["id"].get<std::string>() : "";
  std::ostringstream b;
  auto values_text = [&](const json& v) {
    std::string s;
    for (const Axis& a : sweep.axes) {
      const json& x = v["values"][a.label];
      s += (s.empty() ? "" : ", ") + a.label + " = " + shown(x);
    }
    return s;
  };

  // Best variant and counts.
  b << "<section id=\"summary\"><h2>Summary</h2><p>" << results["done"].get<int>() << " of " << results["total"].get<int>()
    << " variants ran: " << results["ok"].get<int>() << " ok, " << results["failed"].get<int>() << " failed"
    << (results["finished"].get<bool>() ? "" : " (the sweep did not finish: <code>--resume</code> runs the rest)") << ". Wall time "
    << fmt(results["wall_time"].get<double>(), 3) << " s.</p>";
  if (!sweep.rank.by.empty()) {
    b << "<p>Ranked by <b>" << html::escape(sweep.rank.by) << "</b> (" << (sweep.rank.descending ? "largest" : "smallest") << " first)";
    if (!sweep.rank.where.empty()) b << " among the variants where <code>" << html::escape(sweep.rank.where) << "</code>";
    b << ". ";
    if (!best.empty()) {
      const json& v = *order.front();
      b << "Best: <a href=\"#v-" << best << "\">variant " << best << "</a> (" << html::escape(values_text(v)) << "), "
        << html::escape(sweep.rank.by) << " = " << html::escape(number(v["metrics"][sweep.rank.by]) ? fmt(*number(v["metrics"][sweep.rank.by]), 6) : shown(v["metrics"][sweep.rank.by])) << ".";
    } else {
      b << "No variant satisfies the condition.";
    }
    b << "</p>";
  }
  b << "</section>";

  // The table.
  b << "<section><h2>Results</h2><div class=\"wide\"><table id=\"results\" class=\"sortable\"><thead><tr><th>rank</th><th class=\"text\">variant</th>"
       "<th class=\"text\">status</th>";
  for (const Axis& a : sweep.axes) b << "<th class=\"text\">" << html::escape(a.label) << "</th>";
  for (const std::string& m : sweep.metrics) b << "<th>" << html::escape(m) << "</th>";
  b << "<th>wall time</th><th class=\"text\">error</th></tr></thead><tbody>\n";
  for (const json* vp : order) {
    const json& v = *vp;
    const std::string id = v["id"].get<std::string>(), st = v["status"].get<std::string>();
    b << "<tr" << (id == best ? " class=\"best\"" : "") << ">" << cell(v["rank"]) << "<td class=\"text\" data-v=\"" << id
      << "\"><a href=\"#v-" << id << "\">" << id << "</a></td><td class=\"text " << st << "\" data-v=\"" << st << "\">" << st << "</td>";
    for (const Axis& a : sweep.axes) b << cell(v["values"][a.label], true);
    for (const std::string& m : sweep.metrics) b << cell(v["metrics"][m]);
    b << cell(v["wall_time"]) << "<td class=\"err\">" << (v["error"].is_string() ? html::escape(v["error"].get<std::string>()) : "")
      << "</td></tr>\n";
  }
  b << "</tbody></table></div></section>";

  // Charts: every metric per variant; over each numeric axis, one line per value of another axis.
  b << "<section><h2>Metrics over the varied values</h2><div class=\"charts\">";
  std::vector<bool> numeric(sweep.axes.size(), true);
  for (size_t a = 0; a < sweep.axes.size(); ++a)
    for (const json& v : variants) numeric[a] = numeric[a] && number(v["values"][sweep.axes[a].label]).has_value() && !v["values"][sweep.axes[a].label].is_boolean();
  for (const std::string& m : sweep.metrics) {
    std::vector<std::pair<std::string, std::optional<double>>> items;
    for (const json& v : variants) items.emplace_back(v["id"].get<std::string>(), number(v["metrics"][m]));
    b << bars(m + " per variant", m, items, best);
    for (size_t a = 0; a < sweep.axes.size(); ++a) {
      if (!numeric[a]) continue;
      // Colour by the first other axis (its values as series), at most 8 of them.
      int by = -1;
      for (size_t o = 0; o < sweep.axes.size() && by < 0; ++o)
        if (o != a && sweep.axes[o].values.size() <= 8 && sweep.mode != Mode::Random) by = static_cast<int>(o);
      std::map<std::string, Series> series;
      std::vector<std::string> names;
      for (const json& v : variants) {
        const std::optional<double> x = number(v["values"][sweep.axes[a].label]), y = number(v["metrics"][m]);
        if (!x || !y) continue;
        const std::string key = by < 0 ? "" : sweep.axes[static_cast<size_t>(by)].label + " = " + shown(v["values"][sweep.axes[static_cast<size_t>(by)].label]);
        if (!series.count(key)) {
          names.push_back(key);
          series[key].name = key;
        }
        series[key].points.emplace_back(*x, *y);
      }
      std::vector<Series> list;
      for (const std::string& n : names) list.push_back(series[n]);
      b << scatter(m + " over " + sweep.axes[a].label, sweep.axes[a].label, m, list);
    }
  }
  b << "</div></section>";

  // Per variant.
  b << "<section><h2>Variants</h2>";
  for (const json& v : variants) {
    const std::string id = v["id"].get<std::string>(), st = v["status"].get<std::string>();
    b << "<details id=\"v-" << id << "\"" << (id == best ? " open" : "") << "><summary>" << id << " <span class=\"" << st << "\">" << st
      << "</span> <span class=\"muted\">" << html::escape(values_text(v)) << "</span></summary>";
    if (v["error"].is_string()) b << "<p class=\"failed\">" << html::escape(v["error"].get<std::string>()) << "</p>";
    b << "<table class=\"kv\">";
    for (const std::string& m : sweep.metrics) b << "<tr><td>" << html::escape(m) << "</td>" << cell(v["metrics"][m], true) << "</tr>";
    b << "</table>";
    b << "<p><a href=\"variants/" << id << ".yaml\">the variant's scene (variants/" << id << ".yaml)</a></p>";
    if (st == "ok") {
      std::vector<std::string> files;
      try {
        const json rep = json::parse(read_file(fs::path(output_dir) / "variants" / id / "report.json"));
        for (const json& f : rep.value("files", json::array()))
          if (f.is_string() && fs::exists(fs::path(output_dir) / "variants" / id / f.get<std::string>())) files.push_back(f.get<std::string>());
      } catch (const std::exception&) {
      }
      b << run_files("variants/" + id + "/", files);
    }
    b << "</details>";
  }
  b << "</section>";

  const auto [replays, tail] = replay_section(results, output_dir);
  b << replays;

  b << "<section><h2>Definitions</h2><h3>Sweep file (" << html::escape(sweep.source) << ")</h3><pre>" << html::escape(sweep.text)
    << "</pre><h3>Base scene (" << html::escape(sweep.scene) << ")</h3><pre>" << html::escape(scene_text) << "</pre></section>";
  const char* mode = sweep.mode == Mode::Grid ? "grid" : sweep.mode == Mode::Zip ? "zip" : "random";
  return html::page("klimt sweep: " + sweep.name,
                    html::escape(sweep.scene) + " &middot; " + mode + " over " + std::to_string(sweep.axes.size()) + " entries &middot; " +
                        std::to_string(sweep.variants.size()) + " variants",
                    b.str(), tail);
}

}  // namespace detail
}  // namespace klimt::sweep
