// Frequency responses estimated from an input record u and an output record y: H1 with Welch's
// averaging (Hann windows, half overlap) and its coherence, whole periods of a periodic input,
// sine dwell, and the transform of a step's derivative; peaks, dips and the bandwidth of the
// magnitude.
#include <algorithm>
#include <cmath>
#include <complex>
#include <unsupported/Eigen/FFT>

#include <Eigen/Dense>

#include "klimt/error.hpp"
#include "klimt/response.hpp"

namespace klimt::response {
namespace {

using cd = std::complex<double>;

double db(double magnitude) { return 20 * std::log10(std::max(magnitude, 1e-300)); }
double deg(double rad) { return rad * 180 / M_PI; }

// Phases unwrapped along frequency (no jumps of more than 180 degrees between points).
void unwrap(std::vector<FrequencyPoint>& points) {
  for (size_t i = 1; i < points.size(); ++i) {
    double p = points[i].phase_deg;
    while (p - points[i - 1].phase_deg > 180) p -= 360;
    while (p - points[i - 1].phase_deg < -180) p += 360;
    points[i].phase_deg = p;
  }
}

FrequencyPoint point(double f, cd H, std::optional<double> coherence) {
  FrequencyPoint p;
  p.f_hz = f;
  p.magnitude_db = db(std::abs(H));
  p.phase_deg = deg(std::arg(H));
  p.coherence = coherence;
  return p;
}

}  // namespace

FrequencyEstimate h1_welch(const std::vector<double>& u, const std::vector<double>& y, double fs, int nseg, double f_lo,
                           double f_hi) {
  FrequencyEstimate out;
  out.method = "h1-welch-hann";
  const int N = static_cast<int>(std::min(u.size(), y.size()));
  if (nseg < 8 || nseg > N) throw Error("frequency response: a segment of " + std::to_string(nseg) + " samples for a record of " + std::to_string(N));
  const int hop = nseg / 2;
  const int bins = nseg / 2 + 1;
  std::vector<double> w(nseg), su(nseg), sy(nseg);
  for (int k = 0; k < nseg; ++k) w[k] = 0.5 * (1 - std::cos(2 * M_PI * k / nseg));  // periodic Hann
  std::vector<double> Suu(bins, 0.0), Syy(bins, 0.0);
  std::vector<cd> Syu(bins, 0.0), U, Y;
  Eigen::FFT<double> fft;
  int count = 0;
  for (int start = 0; start + nseg <= N; start += hop, ++count) {
    double mu = 0, my = 0;
    for (int k = 0; k < nseg; ++k) {
      mu += u[start + k];
      my += y[start + k];
    }
    mu /= nseg;
    my /= nseg;
    for (int k = 0; k < nseg; ++k) {
      su[k] = w[k] * (u[start + k] - mu);
      sy[k] = w[k] * (y[start + k] - my);
    }
    fft.fwd(U, su);
    fft.fwd(Y, sy);
    for (int b = 0; b < bins; ++b) {
      Suu[b] += std::norm(U[b]);
      Syy[b] += std::norm(Y[b]);
      Syu[b] += Y[b] * std::conj(U[b]);
    }
  }
  out.segment = nseg / fs;
  out.averages = count;
  const double floor = 1e-14 * *std::max_element(Suu.begin(), Suu.end());
  for (int b = 1; b < bins; ++b) {
    const double f = b * fs / nseg;
    if (f < f_lo - 1e-12 || f > f_hi + 1e-12 || !(Suu[b] > floor)) continue;
    const double coh = Syy[b] > 0 ? std::norm(Syu[b]) / (Suu[b] * Syy[b]) : 0.0;
    out.points.push_back(point(f, Syu[b] / Suu[b], std::min(1.0, coh)));
  }
  unwrap(out.points);
  return out;
}

FrequencyEstimate periodic_average(const std::vector<double>& u, const std::vector<double>& y, double fs,
                                   int period, int skip, const std::vector<double>& lines_hz) {
  FrequencyEstimate out;
  out.method = "periodic-average";
  const int N = static_cast<int>(std::min(u.size(), y.size()));
  const int periods = period > 0 ? (N - skip) / period : 0;
  if (periods < 1) throw Error("frequency response: the record holds no whole period after the transient");
  out.segment = period / fs;
  out.averages = periods;
  for (double f : lines_hz) {
    const long line = std::lround(f * period / fs);
    cd su = 0, sy = 0, syu = 0;
    double suu = 0, syy = 0;
    for (int p = 0; p < periods; ++p) {
      cd U = 0, Y = 0;
      const int start = skip + p * period;
      for (int k = 0; k < period; ++k) {
        const cd e = std::polar(1.0, -2 * M_PI * static_cast<double>(line) * k / period);
        U += u[start + k] * e;
        Y += y[start + k] * e;
      }
      su += U;
      sy += Y;
      syu += Y * std::conj(U);
      suu += std::norm(U);
      syy += std::norm(Y);
    }
    const double coh = suu > 0 && syy > 0 ? std::norm(syu) / (suu * syy) : 0.0;
    out.points.push_back(point(line * fs / period, sy / su, std::min(1.0, coh)));
  }
  unwrap(out.points);
  return out;
}

FrequencyEstimate sine_dwell(const std::vector<double>& u, const std::vector<double>& y, double fs, double f_hz, int skip) {
  FrequencyEstimate out;
  out.method = "sine-dwell";
  const int N = static_cast<int>(std::min(u.size(), y.size()));
  if (N - skip < 8) throw Error("frequency response: too few samples after the transient for a sine dwell");
  // Least squares of a cos + b sin + c, the same regressors for both records.
  Eigen::MatrixXd A(N - skip, 3);
  Eigen::VectorXd bu(N - skip), by(N - skip);
  const double w = 2 * M_PI * f_hz;
  for (int k = skip; k < N; ++k) {
    const double t = k / fs;
    A.row(k - skip) << std::cos(w * t), std::sin(w * t), 1.0;
    bu[k - skip] = u[k];
    by[k - skip] = y[k];
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::Vector3d cu = qr.solve(bu), cy = qr.solve(by);
  // a cos + b sin = Re((a - i b) e^{i w t})
  const cd U(cu[0], -cu[1]), Y(cy[0], -cy[1]);
  const Eigen::VectorXd residual = by - A * cy;
  const double variance = (by.array() - by.mean()).square().sum();
  const double explained = variance > 0 ? 1 - residual.squaredNorm() / variance : 0.0;
  out.averages = 1;
  out.points.push_back(point(f_hz, Y / U, std::clamp(explained, 0.0, 1.0)));
  return out;
}

FrequencyEstimate step_derivative(const std::vector<double>& u, const std::vector<double>& y, double fs, double f_lo,
                                  double f_hi) {
  FrequencyEstimate out;
  out.method = "step-derivative";
  const size_t N = std::min(u.size(), y.size());
  if (N < 8) throw Error("frequency response: the record is too short");
  size_t nfft = 1;
  while (nfft < N) nfft <<= 1;
  std::vector<double> du(nfft, 0.0), dy(nfft, 0.0);
  for (size_t k = 1; k < N; ++k) {
    du[k] = u[k] - u[k - 1];
    dy[k] = y[k] - y[k - 1];
  }
  Eigen::FFT<double> fft;
  std::vector<cd> U, Y;
  fft.fwd(U, du);
  fft.fwd(Y, dy);
  double umax = 0;
  for (size_t b = 0; b <= nfft / 2; ++b) umax = std::max(umax, std::abs(U[b]));
  for (size_t b = 1; b <= nfft / 2; ++b) {
    const double f = static_cast<double>(b) * fs / static_cast<double>(nfft);
    if (f < f_lo - 1e-12 || f > f_hi + 1e-12 || !(std::abs(U[b]) > 1e-6 * umax)) continue;
    out.points.push_back(point(f, Y[b] / U[b], std::nullopt));
  }
  out.averages = 1;
  unwrap(out.points);
  return out;
}

std::vector<Peak> find_peaks(const std::vector<FrequencyPoint>& points, bool dips, double prominence_db) {
  // Points whose estimate can be trusted (coherence 0.5 or more where there is one).
  std::vector<double> f, m;
  for (const FrequencyPoint& p : points)
    if (!p.coherence || *p.coherence >= 0.5) {
      f.push_back(p.f_hz);
      m.push_back(dips ? -p.magnitude_db : p.magnitude_db);
    }
  std::vector<Peak> out;
  const size_t n = m.size();
  for (size_t i = 1; i + 1 < n; ++i) {
    if (!(m[i] > m[i - 1] && m[i] >= m[i + 1])) continue;
    // Topographic prominence: the deeper of the two valleys down to a higher point (or the end).
    double left = m[i], right = m[i];
    for (size_t j = i; j-- > 0 && m[j] <= m[i];) left = std::min(left, m[j]);
    for (size_t j = i + 1; j < n && m[j] <= m[i]; ++j) right = std::min(right, m[j]);
    if (m[i] - std::max(left, right) < prominence_db) continue;
    // The parabola through the three points (unevenly spaced in general).
    const double x0 = f[i - 1], x1 = f[i], x2 = f[i + 1], y0 = m[i - 1], y1 = m[i], y2 = m[i + 1];
    const double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1), a = (d12 - d01) / (x2 - x0);
    double xf = x1, yf = y1;
    if (a < 0) {
      const double b = d01 - a * (x0 + x1);
      xf = std::clamp(-b / (2 * a), x0, x2);
      yf = y0 + d01 * (xf - x0) + a * (xf - x0) * (xf - x1);
    }
    out.push_back({xf, dips ? -yf : yf});
  }
  return out;
}

std::optional<double> bandwidth(const std::vector<FrequencyPoint>& points, std::optional<double> reference_db) {
  if (points.empty()) return std::nullopt;
  const double level = reference_db.value_or(points.front().magnitude_db) - 3;
  for (size_t i = 1; i < points.size(); ++i)
    if (points[i].magnitude_db < level) {
      const FrequencyPoint &a = points[i - 1], &b = points[i];
      const double u = (level - a.magnitude_db) / (b.magnitude_db - a.magnitude_db);
      return std::exp(std::log(a.f_hz) + u * (std::log(b.f_hz) - std::log(a.f_hz)));
    }
  return std::nullopt;
}

}  // namespace klimt::response
