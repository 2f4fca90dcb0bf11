// Deterministic elementary functions for the reference model.
//
// glibc (host build) and newlib (Cortex-M3 build) round exp/log/sin/cos
// differently in the last bit, and the host and QEMU builds must produce
// bit-identical samples. These use only +, -, *, / and exact scaling, so any
// IEEE-754 double implementation gives the same bits (with -ffp-contract=off).
// Accuracy: a few ulp over the ranges the RM uses, far below the model's needs.
#pragma once
#include <stdint.h>
#include <string.h>

namespace ocs {
namespace detmath {

inline double scale2(double x, int k) {  // x * 2^k, exact for the ranges used here
  while (k > 1000) { x *= 0x1p1000; k -= 1000; }
  while (k < -1000) { x *= 0x1p-1000; k += 1000; }
  uint64_t bits = static_cast<uint64_t>(1023 + k) << 52;
  double factor;
  memcpy(&factor, &bits, sizeof factor);
  return x * factor;
}

inline double round_half_away(double x) {
  return static_cast<double>(static_cast<int64_t>(x < 0 ? x - 0.5 : x + 0.5));
}

inline double exp(double x) {
  if (x > 709.0) return 0x1p1023 * 2.0;  // overflow to inf
  if (x < -745.0) return 0.0;
  const double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  const double k = round_half_away(x * 1.44269504088896338700e+00);
  const double r = (x - k * ln2_hi) - k * ln2_lo;  // |r| <= ln2 / 2
  double term = 1.0, sum = 1.0;
  for (int n = 1; n <= 14; ++n) {
    term = term * r / n;
    sum += term;
  }
  return scale2(sum, static_cast<int>(k));
}

inline double log(double x) {  // x > 0, finite
  uint64_t bits;
  memcpy(&bits, &x, sizeof bits);
  int k = static_cast<int>((bits >> 52) & 0x7FF) - 1023;
  bits = (bits & 0x000FFFFFFFFFFFFFull) | 0x3FF0000000000000ull;  // mantissa in [1, 2)
  double m;
  memcpy(&m, &bits, sizeof m);
  if (m > 1.41421356237309504880) {
    m *= 0.5;
    ++k;
  }
  const double s = (m - 1.0) / (m + 1.0), s2 = s * s;  // |s| <= 0.1716
  double term = s, sum = s;
  for (int n = 3; n <= 25; n += 2) {
    term *= s2;
    sum += term / n;
  }
  const double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  return k * ln2_hi + (2.0 * sum + k * ln2_lo);
}

inline double pow(double base, double exponent) {  // base > 0
  return exp(exponent * log(base));
}

// sin and cos on |x| <= pi/4 by Taylor series.
inline double sin_reduced(double x) {
  const double x2 = x * x;
  double term = x, sum = x;
  for (int n = 2; n <= 20; n += 2) {
    term = -term * x2 / (n * (n + 1));
    sum += term;
  }
  return sum;
}
inline double cos_reduced(double x) {
  const double x2 = x * x;
  double term = 1.0, sum = 1.0;
  for (int n = 1; n <= 19; n += 2) {
    term = -term * x2 / (n * (n + 1));
    sum += term;
  }
  return sum;
}

inline void sincos(double x, double& s, double& c) {
  // x = q * pi/2 + r, |r| <= pi/4 (Cody-Waite with a two-part pi/2).
  const double pio2_hi = 1.57079632673412561417e+00, pio2_lo = 6.07710050650619224932e-11;
  const double q = round_half_away(x * 6.36619772367581382433e-01);
  const double r = (x - q * pio2_hi) - q * pio2_lo;
  const double sr = sin_reduced(r), cr = cos_reduced(r);
  switch (static_cast<int64_t>(q) & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

}  // namespace detmath
}  // namespace ocs
