// sin and cos of all joint angles at once, for fk (with libm they were the largest single cost
// of a small chain's fk). Cody-Waite reduction by pi/2 in three parts (pi/2 split with 33-bit
// heads, exact products for |k| < 2^20), then the Taylor series to x^17 / x^16 on [-pi/4, pi/4]:
// truncation below 5e-18, i.e. within 2 ulp of libm for |x| < 1e5 rad. Beyond that, or for
// non-finite input, libm is used.
#pragma once

#include <cmath>

namespace klimt::detail {

/// sincos of n angles at once, written without branches so that the compiler vectorizes it.
/// Angles of magnitude 1e5 or more (or not finite) go through libm.
inline void sincos_many(const double* x, double* s, double* c, int n) {
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double P1 = 1.5707963267341256e+00, P2 = 6.077100506303966e-11, P3 = 2.0222662487959506e-21;
  constexpr double kRound = 6755399441055744.0;
  long long large = 0;  // a sum reduction inside the loop, which keeps it vectorizable
  for (int i = 0; i < n; ++i) {
    const double xi = x[i];
    large += !(std::abs(xi) < 1e5);
    // k = round(x 2/pi); its low bits (the quadrant) sit in the mantissa of y.
    const double y = xi * kTwoOverPi + kRound;
    const double k = y - kRound;
    long long bits;
    __builtin_memcpy(&bits, &y, sizeof bits);
    const double r = ((xi - k * P1) - k * P2) - k * P3;
    const double r2 = r * r;
    const double sr = r + r * r2 * (-1.0 / 6 + r2 * (1.0 / 120 + r2 * (-1.0 / 5040 + r2 * (1.0 / 362880 +
                      r2 * (-1.0 / 39916800 + r2 * (1.0 / 6227020800 + r2 * (-1.0 / 1307674368000 +
                      r2 * (1.0 / 355687428096000))))))));
    const double cr = 1 + r2 * (-0.5 + r2 * (1.0 / 24 + r2 * (-1.0 / 720 + r2 * (1.0 / 40320 +
                      r2 * (-1.0 / 3628800 + r2 * (1.0 / 479001600 + r2 * (-1.0 / 87178291200 +
                      r2 * (1.0 / 20922789888000))))))));
    // Quadrant q = k mod 4: (s, c) = (sr, cr), (cr, -sr), (-sr, -cr), (-cr, sr). Plain selects,
    // which the vectorizer turns into blends.
    const long long quadrant = bits & 3;
    const double ss = (quadrant & 1) ? cr : sr, cc = (quadrant & 1) ? sr : cr;
    s[i] = (quadrant & 2) ? -ss : ss;
    c[i] = ((quadrant + 1) & 2) ? -cc : cc;
  }
  if (large)
    for (int i = 0; i < n; ++i)
      if (!(std::abs(x[i]) < 1e5)) {
        s[i] = std::sin(x[i]);
        c[i] = std::cos(x[i]);
      }
}

}  // namespace klimt::detail
