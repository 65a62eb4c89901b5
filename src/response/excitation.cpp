// Excitation signals: their grammar ("chirp:0.5:40:0.01") and their values and derivatives over a
// run. Every signal holds its value at the end of the excitation afterwards.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "io/number.hpp"
#include "klimt/error.hpp"
#include "klimt/response.hpp"

namespace klimt::response {
namespace {

using Kind = Excitation::Kind;

std::vector<std::string> fields(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ':')) out.push_back(item);
  if (!text.empty() && text.back() == ':') out.push_back("");
  return out;
}

// The longest maximum-length sequence klimt generates, and the feedback taps of each order
// (Fibonacci LFSR, taps counted from 1; the classic table of primitive polynomials).
struct Taps {
  int order;
  int taps[4];
};
constexpr Taps kTaps[] = {{7, {7, 6, 0, 0}},     {9, {9, 5, 0, 0}},      {10, {10, 7, 0, 0}},
                          {11, {11, 9, 0, 0}},   {12, {12, 11, 10, 4}},  {13, {13, 12, 11, 8}},
                          {14, {14, 13, 12, 2}}, {15, {15, 14, 0, 0}},   {16, {16, 15, 13, 4}},
                          {17, {17, 14, 0, 0}},  {18, {18, 11, 0, 0}},   {19, {19, 18, 17, 14}},
                          {20, {20, 17, 0, 0}}};

// One period of a maximum-length sequence long enough for `samples` (or the longest there is).
std::vector<signed char> ml_sequence(long samples) {
  const Taps* t = &kTaps[0];
  for (const Taps& c : kTaps) {
    t = &c;
    if ((1L << c.order) - 1 >= samples) break;
  }
  const long period = (1L << t->order) - 1;
  std::vector<signed char> bits(static_cast<size_t>(period));
  unsigned long state = 1;
  for (long k = 0; k < period; ++k) {
    bits[static_cast<size_t>(k)] = (state & 1) ? 1 : -1;
    unsigned long feedback = 0;
    for (int tap : t->taps)
      if (tap > 0) feedback ^= (state >> (t->order - tap)) & 1;  // right shift: tap n is bit 0
    state = (state >> 1) | (feedback << (t->order - 1));
  }
  return bits;
}

}  // namespace

const char* to_string(Kind kind) {
  switch (kind) {
    case Kind::Step: return "step";
    case Kind::Impulse: return "impulse";
    case Kind::Sine: return "sine";
    case Kind::Chirp: return "chirp";
    case Kind::Prbs: return "prbs";
    case Kind::Multisine: return "multisine";
  }
  return "?";
}

Excitation parse_excitation(const std::string& text) {
  const std::vector<std::string> f = fields(text);
  const std::string where = "--excite '" + text + "'";
  const std::string grammar =
      " (expected step:AMP, impulse:AMP, sine:F_HZ:AMP, chirp:F0_HZ:F1_HZ:AMP, prbs:AMP or multisine:F0_HZ:F1_HZ:AMP)";
  if (f.empty()) throw Error(where + ": empty" + grammar);
  Excitation e;
  size_t want = 0;
  if (f[0] == "step") e.kind = Kind::Step, want = 2;
  else if (f[0] == "impulse") e.kind = Kind::Impulse, want = 2;
  else if (f[0] == "sine") e.kind = Kind::Sine, want = 3;
  else if (f[0] == "chirp") e.kind = Kind::Chirp, want = 4;
  else if (f[0] == "prbs") e.kind = Kind::Prbs, want = 2;
  else if (f[0] == "multisine") e.kind = Kind::Multisine, want = 4;
  else throw Error(where + ": unknown excitation '" + f[0] + "'" + grammar);
  if (f.size() != want)
    throw Error(where + ": " + f[0] + " takes " + std::to_string(want - 1) + " value" + (want > 2 ? "s" : "") + grammar);
  std::vector<double> v;
  for (size_t i = 1; i < f.size(); ++i) {
    const std::optional<double> x = detail::parse_number(f[i]);
    if (!x || !std::isfinite(*x)) throw Error(where + ": '" + f[i] + "' is not a finite number");
    v.push_back(*x);
  }
  e.amplitude = v.back();
  if (e.amplitude == 0) throw Error(where + ": the amplitude is 0");
  if (want >= 3) e.f0 = v[0];
  if (want == 4) e.f1 = v[1];
  if (want >= 3 && !(e.f0 > 0)) throw Error(where + ": the frequency " + format_number(e.f0) + " Hz must be positive");
  if (want == 4 && !(e.f1 > e.f0))
    throw Error(where + ": the end frequency " + format_number(e.f1) + " Hz must be above the start " + format_number(e.f0) + " Hz");
  return e;
}

std::string to_string(const Excitation& e) {
  std::string s = to_string(e.kind);
  if (e.kind == Kind::Sine || e.kind == Kind::Chirp || e.kind == Kind::Multisine) s += ":" + format_number(e.f0);
  if (e.kind == Kind::Chirp || e.kind == Kind::Multisine) s += ":" + format_number(e.f1);
  return s + ":" + format_number(e.amplitude);
}

Signal::Signal(const Excitation& e, double dt, double duration) : excitation_(e), dt_(dt), duration_(duration) {
  if (e.kind == Kind::Prbs) bits_ = ml_sequence(std::lround(duration / dt) + 1);
  if (e.kind == Kind::Multisine) {
    // Lines k / T of a period T that holds the lowest frequency twice; up to 100 of them spaced
    // logarithmically between f0 and f1, with Schroeder's phases for a low crest factor.
    const long samples = std::max<long>(4, std::lround(2 / (e.f0 * dt)));
    period_ = samples * dt;
    const long k0 = std::max<long>(1, std::lround(std::ceil(e.f0 * period_ - 1e-9)));
    const long k1 = std::max<long>(k0, std::lround(std::floor(e.f1 * period_ + 1e-9)));
    std::vector<long> ks;
    const int wanted = 100;
    for (int i = 0; i < wanted; ++i) {
      const double x = wanted == 1 ? 0 : static_cast<double>(i) / (wanted - 1);
      const long k = std::lround(k0 * std::pow(static_cast<double>(k1) / k0, x));
      if (ks.empty() || k > ks.back()) ks.push_back(k);
    }
    const double count = static_cast<double>(ks.size());
    for (size_t i = 0; i < ks.size(); ++i) {
      lines_hz_.push_back(ks[i] / period_);
      phases_.push_back(-M_PI * static_cast<double>(i) * static_cast<double>(i + 1) / count);
    }
    // Scaled so that the peak over a period is the amplitude.
    scale_ = 1;
    double peak = 0;
    for (long k = 0; k < samples; ++k) peak = std::max(peak, std::abs(value(k * dt) / e.amplitude));
    scale_ = peak > 0 ? 1 / peak : 1;
  }
}

bool Signal::smooth() const {
  return excitation_.kind == Kind::Sine || excitation_.kind == Kind::Chirp || excitation_.kind == Kind::Multisine;
}

double Signal::stop_time() const {
  switch (excitation_.kind) {
    case Kind::Step: return excitation_.start;
    case Kind::Impulse: return excitation_.start + dt_;
    default: return duration_;
  }
}

double Signal::value(double t) const {
  const Excitation& e = excitation_;
  const double A = e.amplitude;
  if (t > duration_ && e.kind != Kind::Step && e.kind != Kind::Impulse) t = duration_;
  const long k = std::lround(t / dt_);
  switch (e.kind) {
    case Kind::Step: return t + 0.5 * dt_ >= e.start ? A : 0.0;
    case Kind::Impulse: return k == std::lround(e.start / dt_) ? A / dt_ : 0.0;
    case Kind::Sine: return A * std::sin(2 * M_PI * e.f0 * t);
    case Kind::Chirp: {
      const double L = std::log(e.f1 / e.f0);
      return A * std::sin(2 * M_PI * e.f0 * duration_ / L * std::expm1(L * t / duration_));
    }
    case Kind::Prbs: return A * bits_[static_cast<size_t>(k) % bits_.size()];
    case Kind::Multisine: {
      double s = 0;
      for (size_t i = 0; i < lines_hz_.size(); ++i) s += std::sin(2 * M_PI * lines_hz_[i] * t + phases_[i]);
      return A * scale_ * s;
    }
  }
  return 0;
}

double Signal::rate(double t) const {
  const Excitation& e = excitation_;
  if (!smooth() || t > duration_) return 0;
  const double A = e.amplitude;
  switch (e.kind) {
    case Kind::Sine: return A * 2 * M_PI * e.f0 * std::cos(2 * M_PI * e.f0 * t);
    case Kind::Chirp: {
      const double L = std::log(e.f1 / e.f0);
      const double phase = 2 * M_PI * e.f0 * duration_ / L * std::expm1(L * t / duration_);
      return A * std::cos(phase) * 2 * M_PI * e.f0 * std::exp(L * t / duration_);
    }
    case Kind::Multisine: {
      double s = 0;
      for (size_t i = 0; i < lines_hz_.size(); ++i) {
        const double w = 2 * M_PI * lines_hz_[i];
        s += w * std::cos(w * t + phases_[i]);
      }
      return A * scale_ * s;
    }
    default: return 0;
  }
}

double Signal::acceleration(double t) const {
  const Excitation& e = excitation_;
  if (!smooth() || t > duration_) return 0;
  const double A = e.amplitude;
  switch (e.kind) {
    case Kind::Sine: {
      const double w = 2 * M_PI * e.f0;
      return -A * w * w * std::sin(w * t);
    }
    case Kind::Chirp: {
      const double L = std::log(e.f1 / e.f0);
      const double phase = 2 * M_PI * e.f0 * duration_ / L * std::expm1(L * t / duration_);
      const double w = 2 * M_PI * e.f0 * std::exp(L * t / duration_);
      return A * (-std::sin(phase) * w * w + std::cos(phase) * w * L / duration_);
    }
    case Kind::Multisine: {
      double s = 0;
      for (size_t i = 0; i < lines_hz_.size(); ++i) {
        const double w = 2 * M_PI * lines_hz_[i];
        s -= w * w * std::sin(w * t + phases_[i]);
      }
      return A * scale_ * s;
    }
    default: return 0;
  }
}

const char* to_string(Input input) {
  switch (input) {
    case Input::Reference: return "reference";
    case Input::Torque: return "torque";
    case Input::Force: return "force";
  }
  return "?";
}

Input parse_input(const std::string& text) {
  for (Input i : {Input::Reference, Input::Torque, Input::Force})
    if (text == to_string(i)) return i;
  throw Error("--input: unknown input '" + text + "' (expected reference, torque or force)");
}

const char* to_string(Direction d) {
  static const char* names[] = {"x", "y", "z", "rx", "ry", "rz"};
  return names[static_cast<int>(d)];
}

Direction parse_direction(const std::string& text) {
  for (int i = 0; i < 6; ++i)
    if (text == to_string(static_cast<Direction>(i))) return static_cast<Direction>(i);
  throw Error("--direction: unknown direction '" + text + "' (expected x, y, z, rx, ry or rz)");
}

const char* to_string(Shaper s) {
  switch (s) {
    case Shaper::None: return "none";
    case Shaper::Zv: return "zv";
    case Shaper::Zvd: return "zvd";
  }
  return "?";
}

Shaper parse_shaper(const std::string& text) {
  for (Shaper s : {Shaper::None, Shaper::Zv, Shaper::Zvd})
    if (text == to_string(s)) return s;
  throw Error("--shape: unknown shaper '" + text + "' (expected zv or zvd)");
}

std::vector<Impulse> shaper_impulses(Shaper shaper, double f_hz, double zeta) {
  if (shaper == Shaper::None) return {{0, 1}};
  if (!(f_hz > 0) || !std::isfinite(f_hz)) throw Error("--shape: the mode's frequency must be positive, got " + format_number(f_hz));
  if (!(zeta >= 0 && zeta < 1)) throw Error("--shape: the mode's damping ratio must be in [0, 1), got " + format_number(zeta));
  // Singer and Seering's shapers: impulses half a damped period apart, weighted by the decay
  // K = exp(-zeta pi / sqrt(1 - zeta^2)) so that the mode's responses to them cancel.
  const double wd = 2 * M_PI * f_hz * std::sqrt(1 - zeta * zeta);
  const double half = M_PI / wd;
  const double K = std::exp(-zeta * M_PI / std::sqrt(1 - zeta * zeta));
  if (shaper == Shaper::Zv) {
    const double s = 1 + K;
    return {{0, 1 / s}, {half, K / s}};
  }
  const double s = 1 + 2 * K + K * K;
  return {{0, 1 / s}, {half, 2 * K / s}, {2 * half, K * K / s}};
}

}  // namespace klimt::response
