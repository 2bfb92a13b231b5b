#pragma once
// Random variates from Philox words, written as branch-free inline scalar code
// so that the same function, called inside a loop over lanes (trials), is
// vectorised by the compiler and gives bit-identical results to the scalar call
// (polynomials use explicit std::fma, so floating-point contraction choices of
// the compiler cannot make the two differ).
//
// Definitions (docs/simulator.md, "Variates"):
//   Uniform53(a, b)   = (floor((2^32 a + b) / 2^11) + 1) 2^-53   in (0, 1]
//   UniformOpen32(w)  = (w + 1/2) 2^-32                           in (0, 1)
//   UniformSigned32(w)= (w + 1/2) 2^-31 - 1                       in (-1, 1)
//   Angle(w)          = 2 pi (w + 1/2) 2^-32                      in (0, 2 pi)
//   BoxMuller(a, b, w)= sqrt(-2 ln Uniform53(a, b)) (cos, sin)(Angle(w)),
// two independent N(0, 1) variates (Box and Muller 1958). The radius uses 53
// random bits, so the largest |z| is sqrt(2 * 53 ln 2) = 8.57: the law is the
// normal law conditioned on |z| <= 8.57 (mass cut 1e-17), up to the 2^-32 grid of
// the angle.

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>

namespace boundcheck::sim {

// The constants of LogPositive and SinCosAngle, shared with their lane twins in
// lib/sim/detail/variates_lanes.h (the same numbers, so the same bits). Polynomial
// coefficients are listed from the highest degree down.
namespace variates {
inline constexpr double kLn2Hi = 6.93147180369123816490e-01;  // ln 2, upper 32 bits
inline constexpr double kLn2Lo = 1.90821492927058770002e-10;  // ln 2 - kLn2Hi
inline constexpr double kHalfPi = 1.5707963267948966;
// p(z) = 1/3 + z/5 + ... + z^9/21: ln m = 2 s + 2 s^3 p(s^2), the atanh series.
inline constexpr std::array<double, 10> kAtanhSeries = {
    1.0 / 21.0, 1.0 / 19.0, 1.0 / 17.0, 1.0 / 15.0, 1.0 / 13.0,
    1.0 / 11.0, 1.0 / 9.0,  1.0 / 7.0,  1.0 / 5.0,  1.0 / 3.0};
// sin a = a + a^3 ps(a^2), ps(z) = -1/3! + z/5! - ... + z^7/17!.
inline constexpr std::array<double, 8> kSinTaylor = {
    1.0 / 355687428096000.0, -1.0 / 1307674368000.0, 1.0 / 6227020800.0, -1.0 / 39916800.0,
    1.0 / 362880.0,          -1.0 / 5040.0,          1.0 / 120.0,        -1.0 / 6.0};
// cos a = 1 - a^2 pc(a^2), pc(z) = 1/2! - z/4! + ... + z^8/18!.
inline constexpr std::array<double, 9> kCosTaylor = {
    1.0 / 6402373705728000.0, -1.0 / 20922789888000.0, 1.0 / 87178291200.0,
    -1.0 / 479001600.0,       1.0 / 3628800.0,         -1.0 / 40320.0,
    1.0 / 720.0,              -1.0 / 24.0,             0.5};

template <typename T, std::size_t N, typename Arith, std::size_t... I>
[[gnu::always_inline]] inline T HornerSteps(T x, const std::array<double, N>& c,
                                            std::index_sequence<I...>) {
  T acc = Arith::Splat(c[0]);
  ((acc = Arith::Fma(acc, x, Arith::Splat(c[I + 1]))), ...);
  return acc;
}

// Horner's rule with one fused multiply-add per coefficient,
// fma(... fma(fma(c[0], x, c[1]), x, c[2]) ..., x, c[N-1]), in that order, for a
// double or a pack of lanes: Arith supplies Fma(T, T, T) and Splat(double).
template <typename Arith, typename T, std::size_t N>
[[gnu::always_inline]] inline T Horner(T x, const std::array<double, N>& c) {
  return HornerSteps<T, N, Arith>(x, c, std::make_index_sequence<N - 1>{});
}

struct ScalarArith {
  [[gnu::always_inline]] static double Fma(double a, double b, double c) { return std::fma(a, b, c); }
  [[gnu::always_inline]] static double Splat(double v) { return v; }
};
}  // namespace variates

[[gnu::always_inline]] inline double Uniform53(std::uint32_t hi, std::uint32_t lo) {
  const std::uint64_t v = (static_cast<std::uint64_t>(hi) << 21) | (lo >> 11);
  return (static_cast<double>(static_cast<std::int64_t>(v)) + 1.0) * 0x1p-53;
}

[[gnu::always_inline]] inline double UniformOpen32(std::uint32_t w) { return (static_cast<double>(w) + 0.5) * 0x1p-32; }

[[gnu::always_inline]] inline double UniformSigned32(std::uint32_t w) {
  return (static_cast<double>(w) + 0.5) * 0x1p-31 - 1.0;
}

// Natural logarithm of a positive normal double (not for 0, subnormals, inf,
// NaN). x = 2^e m with m in [sqrt(1/2), sqrt(2)); ln m = 2 atanh(s), s =
// (m - 1)/(m + 1), |s| <= 0.1716, by the atanh series to s^21 (truncation
// below 2.3e-17 relative). Accuracy: a few ulp (tested against std::log).
[[gnu::always_inline]] inline double LogPositive(double x) {
  using variates::kLn2Hi, variates::kLn2Lo;
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  const std::int64_t e = static_cast<std::int64_t>(bits >> 52) - 1023;
  // Mantissa in [1, 2); if it exceeds sqrt(2) halve it (exponent field 1022) and
  // add 1 to the exponent, by integer selects so that lane loops vectorise.
  const std::uint64_t mant = bits & 0x000FFFFFFFFFFFFFull;
  const std::uint64_t big = mant > 0x6A09E667F3BCCull ? 1u : 0u;  // 1 + mant 2^-52 > sqrt(2)
  const double m = std::bit_cast<double>(mant | ((0x3FFull - big) << 52));
  const double ed = static_cast<double>(e + static_cast<std::int64_t>(big));
  const double f = m - 1.0;  // exact (Sterbenz)
  const double s = f / (2.0 + f);
  const double s2 = s * s;
  const double p = variates::Horner<variates::ScalarArith>(s2, variates::kAtanhSeries);
  // ln m = 2 s + 2 s^3 p(s^2)
  const double two_s = 2.0 * s;
  const double log_m = std::fma(two_s * s2, p, two_s);
  return std::fma(ed, kLn2Hi, std::fma(ed, kLn2Lo, log_m));
}

// (cos, sin) of Angle(w) = 2 pi (w + 1/2) 2^-32. The quarter turn k nearest to
// 4 (w + 1/2) 2^-32 is taken in integers, the rest a in [-pi/4, pi/4] goes
// through Taylor polynomials to a^17 (sin) and a^18 (cos), truncation < 1e-19.
[[gnu::always_inline]] inline void SinCosAngle(std::uint32_t w, double* cos_out, double* sin_out) {
  using variates::kHalfPi;
  const std::uint64_t k = (static_cast<std::uint64_t>(w) + (std::uint64_t{1} << 29)) >> 30;  // 0..4
  const double f = (static_cast<double>(static_cast<std::int64_t>(w) -
                                        static_cast<std::int64_t>(k << 30)) + 0.5) * 0x1p-30;
  const double a = f * kHalfPi;
  const double a2 = a * a;
  const double ps = variates::Horner<variates::ScalarArith>(a2, variates::kSinTaylor);
  const double s = std::fma(a * a2, ps, a);
  const double pc = variates::Horner<variates::ScalarArith>(a2, variates::kCosTaylor);
  const double c = std::fma(-a2, pc, 1.0);
  // Rotate (c, s) by q quarter turns with integer selects (no branches, so the
  // lane loops vectorise): q = 0: (c, s); 1: (-s, c); 2: (-c, -s); 3: (s, -c).
  const std::uint64_t q = k & 3u;
  const std::uint64_t swap = 0 - (q & 1u);                       // all ones if q odd
  const std::uint64_t cb = std::bit_cast<std::uint64_t>(c), sb = std::bit_cast<std::uint64_t>(s);
  const std::uint64_t xb = (sb & swap) | (cb & ~swap);
  const std::uint64_t yb = (cb & swap) | (sb & ~swap);
  const std::uint64_t neg_x = ((q + 1u) & 2u) << 62;             // q = 1, 2
  const std::uint64_t neg_y = (q & 2u) << 62;                    // q = 2, 3
  *cos_out = std::bit_cast<double>(xb ^ neg_x);
  *sin_out = std::bit_cast<double>(yb ^ neg_y);
}

// Two independent standard normals from three Philox words (see top).
[[gnu::always_inline]] inline void BoxMuller(std::uint32_t hi, std::uint32_t lo, std::uint32_t angle, double* z0,
                      double* z1) {
  const double r = std::sqrt(-2.0 * LogPositive(Uniform53(hi, lo)));
  double c, s;
  SinCosAngle(angle, &c, &s);
  *z0 = r * c;
  *z1 = r * s;
}

}  // namespace boundcheck::sim
