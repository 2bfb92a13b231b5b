// The independent 8-lane kernel of bench/independent/plant1_lanes8.h: GCC vector
// extensions, 8 doubles (or 8 64-bit integers) per value, one lane per trial.
#include "bench/independent/plant1_lanes8.h"

#include <cmath>
#include <cstring>
#include <initializer_list>

namespace bench_independent {

namespace {

typedef double V __attribute__((vector_size(64)));
typedef std::uint64_t U __attribute__((vector_size(64)));
typedef std::int64_t I __attribute__((vector_size(64)));
constexpr int kL = 8;

inline V S(double x) { return V{} + x; }
inline U SU(std::uint64_t x) { return U{} + x; }
inline V Sel(I mask, V a, V b) { return mask ? a : b; }
inline V Sqrt(V a) {  // one vsqrtpd (-fno-math-errno, bench/CMakeLists.txt)
  V r;
  for (int l = 0; l < 8; ++l) r[l] = std::sqrt(a[l]);
  return r;
}

// Philox4x32-10 (Salmon et al., SC'11) of counter (c0, c1, lo, hi) and key (k0, k1):
// 32-bit words in the low halves of 64-bit lanes.
inline void Philox(U c0, U c1, U c2, U c3, std::uint32_t k0, std::uint32_t k1, U out[4]) {
  const U low = SU(0xFFFFFFFFull);
  for (int r = 0; r < 10; ++r) {
    const U p0 = (c0 & low) * SU(0xD2511F53ull);
    const U p1 = (c2 & low) * SU(0xCD9E8D57ull);
    c0 = ((p1 >> 32) ^ c1 ^ SU(k0)) & low;
    c1 = p1 & low;
    c2 = ((p0 >> 32) ^ c3 ^ SU(k1)) & low;
    c3 = p0 & low;
    k0 += 0x9E3779B9u;
    k1 += 0xBB67AE85u;
  }
  out[0] = c0, out[1] = c1, out[2] = c2, out[3] = c3;
}

inline V ToV(U u) { return __builtin_convertvector((I)u, V); }

// ln x for x in (0, 1] (normal): x = 2^e m, m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(s),
// s = (m - 1) / (m + 1), |s| < 0.172: the series to s^19.
inline V Log(V x) {
  U bits;
  std::memcpy(&bits, &x, sizeof bits);
  I e = (I)bits >> 52;
  e -= 1023;
  U mb = (bits & SU(0x000FFFFFFFFFFFFFull)) | SU(0x3FF0000000000000ull);
  V m;
  std::memcpy(&m, &mb, sizeof m);
  const I big = m > S(1.4142135623730951);
  m = Sel(big, m * 0.5, m);
  e = e + (big & 1);
  const V s = (m - 1.0) / (m + 1.0), s2 = s * s;
  V p = S(1.0 / 19);
  for (double c : {1.0 / 17, 1.0 / 15, 1.0 / 13, 1.0 / 11, 1.0 / 9, 1.0 / 7, 1.0 / 5, 1.0 / 3, 1.0}) p = p * s2 + c;
  return __builtin_convertvector(e, V) * 0.6931471805599453 + 2.0 * s * p;
}

// cos and sin of 2 pi u, u in (0, 1): quarter turns q = round(4u), the rest in
// [-pi/4, pi/4] by Taylor series.
inline void CosSin2Pi(V u, V* c, V* s) {
  const V t = u * 4.0;
  const V qf = __builtin_convertvector(__builtin_convertvector(t + 0.5, I), V);
  const I q = __builtin_convertvector(qf, I) & 3;
  const V a = (t - qf) * 1.5707963267948966, a2 = a * a;
  V ps = S(-1.0 / 1307674368000.0), pc = S(1.0 / 20922789888000.0);
  for (double k : {1.0 / 6227020800.0, -1.0 / 39916800.0, 1.0 / 362880.0, -1.0 / 5040.0, 1.0 / 120.0, -1.0 / 6.0, 1.0})
    ps = ps * a2 + k;
  for (double k : {-1.0 / 87178291200.0, 1.0 / 479001600.0, -1.0 / 3628800.0, 1.0 / 40320.0, -1.0 / 720.0,
                   1.0 / 24.0, -0.5, 1.0})
    pc = pc * a2 + k;
  const V sn = a * ps, cs = pc;
  const I odd = (q & 1) != 0, neg_c = (q == 1) | (q == 2), neg_s = q >= 2;
  const V x = Sel(odd, sn, cs), y = Sel(odd, cs, sn);
  *c = Sel(neg_c, -x, x);
  *s = Sel(neg_s, -y, y);
}

}  // namespace

const char* Plant1Lanes8Target() {
#if defined(__AVX512F__)
  return "AVX-512";
#elif defined(__AVX2__)
  return "AVX2";
#else
  return "SSE2";
#endif
}

void RunPlant1Lanes8(const Plant1& p, std::int64_t trials, std::int64_t horizon, const std::int64_t* grid,
                     int grid_points, double* norms, double* max_control) {
  const std::uint32_t k0 = static_cast<std::uint32_t>(p.seed), k1 = static_cast<std::uint32_t>(p.seed >> 32);
  for (std::int64_t first = 0; first < trials; first += kL) {
    U lo, hi;
    for (int l = 0; l < kL; ++l) {
      const std::uint64_t trial = static_cast<std::uint64_t>(first + l);
      lo[l] = trial & 0xFFFFFFFFu;
      hi[l] = trial >> 32;
    }
    V x0 = S(p.x0[0]), x1 = S(p.x0[1]);
    // Gram sums G = sum z z^T (z = (x0, x1, u)), S = sum x_next z^T; the first two samples.
    V g00 = S(0), g01 = S(0), g02 = S(0), g11 = S(0), g12 = S(0), g22 = S(0);
    V s00 = S(0), s01 = S(0), s02 = S(0), s10 = S(0), s11 = S(0), s12 = S(0);
    V za[2][3], xa[2][2];
    V ub0 = S(0), ub1 = S(0);  // ubar = [U_{2 tau + 1}; U_{2 tau}]
    V umax2 = S(0);
    int gi = 0;
    auto record = [&](std::int64_t t) {
      while (gi < grid_points && grid[gi] == t) {
        const V nrm = x0 * x0 + x1 * x1;
        for (int l = 0; l < kL && first + l < trials; ++l) {
          norms[static_cast<std::size_t>(gi) * trials + first + l] = std::sqrt(nrm[l]);
        }
        ++gi;
      }
    };
    record(0);
    for (std::int64_t t = 0; t < horizon; ++t) {
      if (t % 2 == 0) {
        // thetabar = [a00 a01 b0; a10 a11 b1]: (A0, B0) at tau = 0, else the least squares
        // estimate S G^{-1} (the minimum-norm one from the two samples at t = 2).
        V a00, a01, a10, a11, b0, b1;
        if (t == 0) {
          a00 = S(p.A0[0][0]), a01 = S(p.A0[0][1]), a10 = S(p.A0[1][0]), a11 = S(p.A0[1][1]);
          b0 = S(p.B0[0]), b1 = S(p.B0[1]);
        } else if (t == 2) {
          // theta = X^T K^{-1} Z, K = Z Z^T (2 x 2).
          const V k00 = za[0][0] * za[0][0] + za[0][1] * za[0][1] + za[0][2] * za[0][2];
          const V k01 = za[0][0] * za[1][0] + za[0][1] * za[1][1] + za[0][2] * za[1][2];
          const V k11 = za[1][0] * za[1][0] + za[1][1] * za[1][1] + za[1][2] * za[1][2];
          const V rdet = 1.0 / (k00 * k11 - k01 * k01);
          const V i00 = k11 * rdet, i01 = -k01 * rdet, i11 = k00 * rdet;
          V th[2][3];
          for (int r = 0; r < 2; ++r) {
            const V y0 = xa[0][r] * i00 + xa[1][r] * i01, y1 = xa[0][r] * i01 + xa[1][r] * i11;
            for (int c = 0; c < 3; ++c) th[r][c] = y0 * za[0][c] + y1 * za[1][c];
          }
          a00 = th[0][0], a01 = th[0][1], b0 = th[0][2], a10 = th[1][0], a11 = th[1][1], b1 = th[1][2];
        } else {
          // G^{-1} = adj(G) / det(G), G symmetric 3 x 3.
          const V c00 = g11 * g22 - g12 * g12, c01 = g02 * g12 - g01 * g22, c02 = g01 * g12 - g02 * g11;
          const V c11 = g00 * g22 - g02 * g02, c12 = g01 * g02 - g00 * g12, c22 = g00 * g11 - g01 * g01;
          const V rdet = 1.0 / (g00 * c00 + g01 * c01 + g02 * c02);
          a00 = (s00 * c00 + s01 * c01 + s02 * c02) * rdet;
          a01 = (s00 * c01 + s01 * c11 + s02 * c12) * rdet;
          b0 = (s00 * c02 + s01 * c12 + s02 * c22) * rdet;
          a10 = (s10 * c00 + s11 * c01 + s12 * c02) * rdet;
          a11 = (s10 * c01 + s11 * c11 + s12 * c12) * rdet;
          b1 = (s10 * c02 + s11 * c12 + s12 * c22) * rdet;
        }
        // Deadbeat gain g = R^{-1} Abar^2, R = [Bbar, Abar Bbar]; ubar = sat_D(-g x).
        const V r00 = b0, r10 = b1, r01 = a00 * b0 + a01 * b1, r11 = a10 * b0 + a11 * b1;
        const V q00 = a00 * a00 + a01 * a10, q01 = a00 * a01 + a01 * a11;
        const V q10 = a10 * a00 + a11 * a10, q11 = a10 * a01 + a11 * a11;
        const V rd = 1.0 / (r00 * r11 - r01 * r10);
        const V y0 = q00 * x0 + q01 * x1, y1 = q10 * x0 + q11 * x1;  // Abar^2 x
        ub0 = -(r11 * y0 - r01 * y1) * rd;
        ub1 = -(-r10 * y0 + r00 * y1) * rd;
        const V n2 = ub0 * ub0 + ub1 * ub1;
        const I sat = n2 > S(p.D * p.D);
        const V scale = Sel(sat, p.D / Sqrt(n2), S(1.0));
        ub0 *= scale;
        ub1 *= scale;
      }
      U w[4];
      Philox(SU(static_cast<std::uint32_t>(t)), SU(static_cast<std::uint32_t>(t >> 32)), lo, hi, k0, k1, w);
      const V u1 = (ToV((w[0] << 21) | (w[1] >> 11)) + 1.0) * 0x1p-53;  // (0, 1]
      const V rad = Sqrt(-2.0 * Log(u1));
      V c, s;
      CosSin2Pi((ToV(w[2]) + 0.5) * 0x1p-32, &c, &s);
      const V z0 = rad * c, z1 = rad * s;
      const V v = p.C * ((ToV(w[3]) + 0.5) * 0x1p-31 - 1.0);
      const V u = (t % 2 == 0 ? ub1 : ub0) + v;
      umax2 = Sel(u * u > umax2, u * u, umax2);
      const V n0 = p.A[0][0] * x0 + p.A[0][1] * x1 + p.B[0] * u + p.L[0][0] * z0;
      const V n1 = p.A[1][0] * x0 + p.A[1][1] * x1 + p.B[1] * u + p.L[1][0] * z0 + p.L[1][1] * z1;
      g00 += x0 * x0, g01 += x0 * x1, g02 += x0 * u, g11 += x1 * x1, g12 += x1 * u, g22 += u * u;
      s00 += n0 * x0, s01 += n0 * x1, s02 += n0 * u, s10 += n1 * x0, s11 += n1 * x1, s12 += n1 * u;
      if (t < 2) {
        za[t][0] = x0, za[t][1] = x1, za[t][2] = u;
        xa[t][0] = n0, xa[t][1] = n1;
      }
      x0 = n0, x1 = n1;
      record(t + 1);
    }
    for (int l = 0; l < kL && first + l < trials; ++l) max_control[first + l] = std::sqrt(umax2[l]);
  }
}

}  // namespace bench_independent
