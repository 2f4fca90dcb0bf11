// Deterministic elementary functions for the reference model.
//
// glibc (host build) and newlib (Cortex-M3 build) round exp/log/sin/cos
// differently in the last bit, and the host and QEMU builds must produce
// bit-identical samples. These use only +, -, *, / and exact scaling, so any
// IEEE-754 double implementation gives the same bits (with -ffp-contract=off).
// Series are truncated where the remainder is below 1e-14 relative over the
// reduced ranges (|r| <= pi/4 for sin/cos, |r| <= ln2/2 for exp, |s| <= 0.172
// for log): far below what the model needs, and cheap in soft-float.
#pragma once
#include <stdint.h>
#include <string.h>

namespace ocs {
namespace detmath {

namespace detail {
// 1/n! and 1/(2k+1), folded at compile time (correctly rounded, the same on every target).
constexpr double inv_fact(int n) { return n <= 1 ? 1.0 : inv_fact(n - 1) / n; }
constexpr double kLn2Hi = 6.93147180369123816490e-01, kLn2Lo = 1.90821492927058770002e-10;
constexpr double kInvLn2 = 1.44269504088896338700e+00;
constexpr double kPio2Hi = 1.57079632673412561417e+00, kPio2Lo = 6.07710050650619224932e-11;
constexpr double kTwoOverPi = 6.36619772367581382433e-01;
constexpr double kSqrt2 = 1.41421356237309504880;

inline double from_bits(uint64_t bits) {
  double d;
  memcpy(&d, &bits, sizeof d);
  return d;
}
inline uint64_t to_bits(double d) {
  uint64_t bits;
  memcpy(&bits, &d, sizeof bits);
  return bits;
}
inline int64_t nearest(double x) { return static_cast<int64_t>(x < 0 ? x - 0.5 : x + 0.5); }
}  // namespace detail

inline double exp(double x) {
  using namespace detail;
  if (x > 709.0) return from_bits(0x7FF0000000000000ull);
  if (x < -708.0) return 0.0;
  const int64_t k = nearest(x * kInvLn2);
  const double kd = static_cast<double>(k);
  const double r = (x - kd * kLn2Hi) - kd * kLn2Lo;  // |r| <= ln2 / 2
  double p = inv_fact(13);
  p = p * r + inv_fact(12);
  p = p * r + inv_fact(11);
  p = p * r + inv_fact(10);
  p = p * r + inv_fact(9);
  p = p * r + inv_fact(8);
  p = p * r + inv_fact(7);
  p = p * r + inv_fact(6);
  p = p * r + inv_fact(5);
  p = p * r + inv_fact(4);
  p = p * r + inv_fact(3);
  p = p * r + inv_fact(2);
  p = p * r + 1.0;
  p = p * r + 1.0;
  return p * from_bits(static_cast<uint64_t>(1023 + k) << 52);  // exact scaling by 2^k
}

inline double log(double x) {  // x > 0, finite, normal
  using namespace detail;
  uint64_t bits = to_bits(x);
  int k = static_cast<int>((bits >> 52) & 0x7FF) - 1023;
  double m = from_bits((bits & 0x000FFFFFFFFFFFFFull) | 0x3FF0000000000000ull);  // [1, 2)
  if (m > kSqrt2) {
    m *= 0.5;
    ++k;
  }
  const double s = (m - 1.0) / (m + 1.0), s2 = s * s;  // log m = 2 atanh s
  double p = 1.0 / 17;
  p = p * s2 + 1.0 / 15;
  p = p * s2 + 1.0 / 13;
  p = p * s2 + 1.0 / 11;
  p = p * s2 + 1.0 / 9;
  p = p * s2 + 1.0 / 7;
  p = p * s2 + 1.0 / 5;
  p = p * s2 + 1.0 / 3;
  p = p * s2 + 1.0;
  const double kd = static_cast<double>(k);
  return kd * kLn2Hi + (2.0 * s * p + kd * kLn2Lo);
}

inline double pow(double base, double exponent) {  // base > 0
  return exp(exponent * log(base));
}

inline void sincos(double x, double& s, double& c) {
  using namespace detail;
  const int64_t q = nearest(x * kTwoOverPi);  // x = q pi/2 + r, |r| <= pi/4
  const double qd = static_cast<double>(q);
  const double r = (x - qd * kPio2Hi) - qd * kPio2Lo, r2 = r * r;
  double ps = -inv_fact(15);
  ps = ps * r2 + inv_fact(13);
  ps = ps * r2 - inv_fact(11);
  ps = ps * r2 + inv_fact(9);
  ps = ps * r2 - inv_fact(7);
  ps = ps * r2 + inv_fact(5);
  ps = ps * r2 - inv_fact(3);
  const double sr = r + r * r2 * ps;
  double pc = inv_fact(16);
  pc = pc * r2 - inv_fact(14);
  pc = pc * r2 + inv_fact(12);
  pc = pc * r2 - inv_fact(10);
  pc = pc * r2 + inv_fact(8);
  pc = pc * r2 - inv_fact(6);
  pc = pc * r2 + inv_fact(4);
  pc = pc * r2 - inv_fact(2);
  const double cr = 1.0 + r2 * pc;
  switch (q & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

}  // namespace detmath
}  // namespace ocs
