// Time-domain figures of a response: the step metrics (rise, peak, overshoot, settling,
// steady-state error) and the residual vibration after a stop (amplitude, dominant frequency,
// decay time). Times are interpolated between samples, so that they do not move in steps of dt.
#include <algorithm>
#include <cmath>
#include <complex>
#include <unsupported/Eigen/FFT>

#include "klimt/response.hpp"

namespace klimt::response {
namespace {

// The mean of y over the last 10 % of [t0, t1] (at least the last sample).
double final_value(const std::vector<double>& t, const std::vector<double>& y, size_t first, double t0, double t1) {
  double sum = 0;
  int count = 0;
  for (size_t k = first; k < t.size() && t[k] <= t1 + 1e-12; ++k)
    if (t[k] >= t1 - 0.1 * (t1 - t0)) {
      sum += y[k];
      ++count;
    }
  return count ? sum / count : y.back();
}

// The time where the straight line between samples k-1 and k crosses `level`.
double crossing(const std::vector<double>& t, const std::vector<double>& s, size_t k, double level) {
  const double ds = s[k] - s[k - 1];
  const double u = std::abs(ds) > 0 ? (level - s[k - 1]) / ds : 1.0;
  return t[k - 1] + std::clamp(u, 0.0, 1.0) * (t[k] - t[k - 1]);
}

// The vertex of the parabola through (x-1, a), (x, b), (x+1, c): its offset in [-0.5, 0.5] from x
// and its value.
std::pair<double, double> vertex(double a, double b, double c) {
  const double d = a - 2 * b + c;
  if (std::abs(d) < 1e-300) return {0.0, b};
  const double off = std::clamp(0.5 * (a - c) / d, -0.5, 0.5);
  return {off, b - 0.25 * (a - c) * off};
}

}  // namespace

StepMetrics step_metrics(const std::vector<double>& t, const std::vector<double>& y, double t0, double t1,
                         double target) {
  StepMetrics out;
  if (t.empty() || t.size() != y.size()) return out;
  size_t k0 = 0;  // the last sample at or before the step
  while (k0 + 1 < t.size() && t[k0 + 1] <= t0 + 1e-12) ++k0;
  const double y0 = y[k0];
  const double y_end = final_value(t, y, k0, t0, t1);
  const double change = y_end - y0;
  out.from = y0;
  out.to = target;
  out.final = y_end;
  out.steady_state_error = target - y_end;
  if (std::abs(change) < 1e-12) return out;
  // The response normalised to the change: 0 before the step, 1 at its final value.
  size_t last = k0;
  while (last + 1 < t.size() && t[last + 1] <= t1 + 1e-12) ++last;
  std::vector<double> s(last + 1, 0.0);
  for (size_t k = k0; k <= last; ++k) s[k] = (y[k] - y0) / change;
  std::optional<double> t10, t90;
  size_t peak = k0;
  for (size_t k = k0 + 1; k <= last; ++k) {
    if (!t10 && s[k] >= 0.1) t10 = crossing(t, s, k, 0.1);
    if (!t90 && s[k] >= 0.9) t90 = crossing(t, s, k, 0.9);
    if (s[k] > s[peak]) peak = k;
  }
  if (t10 && t90) out.rise_time = *t90 - *t10;
  double s_peak = s[peak], t_peak = t[peak];
  if (peak > k0 && peak < last) {
    const auto [off, value] = vertex(s[peak - 1], s[peak], s[peak + 1]);
    s_peak = value;
    t_peak = t[peak] + off * (off > 0 ? t[peak + 1] - t[peak] : t[peak] - t[peak - 1]);
  }
  out.overshoot = std::max(0.0, s_peak - 1) * 100;
  if (s_peak > 1 && peak < last) out.peak_time = t_peak - t0;
  // Settling: after the last sample outside the 2 % band, where the line to the next one enters it.
  std::optional<size_t> outside;
  for (size_t k = k0 + 1; k <= last; ++k)
    if (std::abs(s[k] - 1) > 0.02) outside = k;
  if (!outside) {
    out.settling_time = (k0 + 1 <= last ? t[k0 + 1] : t1) - t0;
  } else if (*outside < last) {
    const size_t k = *outside + 1;
    out.settling_time = crossing(t, s, k, s[k - 1] > 1 ? 1.02 : 0.98) - t0;
  }
  return out;
}

ResidualVibration residual_vibration(const std::vector<double>& t, const std::vector<double>& y, double t_stop) {
  std::vector<Eigen::Vector3d> p(y.size(), Eigen::Vector3d::Zero());
  for (size_t k = 0; k < y.size(); ++k) p[k].x() = y[k];
  return residual_vibration(t, p, t_stop);
}

ResidualVibration residual_vibration(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p, double t_stop) {
  ResidualVibration out;
  out.t_stop = t_stop;
  size_t first = 0;
  while (first < t.size() && t[first] < t_stop - 1e-12) ++first;
  if (t.size() < first + 8 || p.size() != t.size()) return out;
  const size_t n = t.size() - first;
  // The rest it comes to: the mean of the last 10 %.
  Eigen::Vector3d rest = Eigen::Vector3d::Zero();
  const size_t tail = std::max<size_t>(1, n / 10);
  for (size_t k = t.size() - tail; k < t.size(); ++k) rest += p[k];
  rest /= static_cast<double>(tail);
  std::vector<double> r(n);
  std::vector<Eigen::Vector3d> d(n);
  for (size_t k = 0; k < n; ++k) {
    d[k] = p[first + k] - rest;
    r[k] = d[k].norm();
  }
  out.peak_amplitude = *std::max_element(r.begin(), r.end());
  if (!(out.peak_amplitude > 1e-15)) return out;
  const double dt = (t.back() - t[first]) / static_cast<double>(n - 1);

  // Dominant frequency: the largest peak of the summed power spectra of the three axes
  // (Hann-windowed, padded to 8 times the length), refined by a parabola through its bins.
  size_t nfft = 1;
  while (nfft < 8 * n) nfft <<= 1;
  Eigen::FFT<double> fft;
  std::vector<double> power(nfft / 2 + 1, 0.0), x(nfft);
  std::vector<std::complex<double>> X;
  for (int axis = 0; axis < 3; ++axis) {
    std::fill(x.begin(), x.end(), 0.0);
    for (size_t k = 0; k < n; ++k) {
      const double w = 0.5 * (1 - std::cos(2 * M_PI * static_cast<double>(k) / static_cast<double>(n - 1)));
      x[k] = w * d[k][axis];
    }
    fft.fwd(X, x);
    for (size_t b = 0; b < power.size(); ++b) power[b] += std::norm(X[b]);
  }
  // Above the window's own main lobe (two bins of the unpadded record).
  const size_t lowest = 16;
  size_t best = lowest;
  for (size_t b = lowest; b + 1 < power.size(); ++b)
    if (power[b] > power[best]) best = b;
  if (best > lowest && best + 1 < power.size() && power[best] > 0) {
    const auto [off, value] = vertex(std::log(power[best - 1] + 1e-300), std::log(power[best]), std::log(power[best + 1] + 1e-300));
    (void)value;
    out.dominant_frequency = (static_cast<double>(best) + off) / (static_cast<double>(nfft) * dt);
  }

  // Decay: the envelope through the local maxima of |r| that stand above the noise, a straight
  // line in log |r| over time.
  std::vector<double> pt, pl;
  for (size_t k = 1; k + 1 < n; ++k)
    if (r[k] > r[k - 1] && r[k] >= r[k + 1] && r[k] > 1e-3 * out.peak_amplitude) {
      const auto [off, value] = vertex(r[k - 1], r[k], r[k + 1]);
      pt.push_back(t[first + k] + off * dt);
      pl.push_back(std::log(value));
    }
  if (pt.size() >= 3) {
    double st = 0, sl = 0, stt = 0, stl = 0;
    const double m = static_cast<double>(pt.size());
    for (size_t i = 0; i < pt.size(); ++i) {
      st += pt[i];
      sl += pl[i];
      stt += pt[i] * pt[i];
      stl += pt[i] * pl[i];
    }
    const double slope = (m * stl - st * sl) / (m * stt - st * st);
    if (slope < 0) out.decay_time = -1 / slope;
  }
  return out;
}

}  // namespace klimt::response
