#pragma once
// Internal to lib/sim: packs of 16 lanes for the fixed-size kernel (one lane =
// one trial). Pd holds 16 doubles, Pu 16 unsigned 64-bit integers, LaneMask one
// bit per lane (bit l = lane l). Every operation is lane-wise and is exactly one
// IEEE operation per lane (add, sub, mul, div, sqrt, fma, compare, select,
// integer ops, int64 -> double conversion), so a lane's result never depends on
// the other lanes or on the lane position, and a pack function written like its
// scalar twin (same operations in the same order, explicit Fma where the scalar
// code has std::fma) gives the scalar function's bits in every lane (tested in
// tests/lib/sim_lanes_test.cc).
//
// Backends: AVX-512 F+DQ intrinsics (two 512-bit registers per pack) when the
// compiler targets them, otherwise plain 16-iteration loops (vectorised by the
// compiler as far as the target allows). Both give the same bits.

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__AVX512F__) && defined(__AVX512DQ__)
#include <immintrin.h>
#define BOUNDCHECK_SIM_AVX512 1
#else
#define BOUNDCHECK_SIM_AVX512 0
#endif

#define BC_PACK_INLINE [[gnu::always_inline]] inline

namespace boundcheck::sim::detail {

inline constexpr int kPackLanes = 16;
using LaneMask = std::uint32_t;  // low 16 bits used
inline constexpr LaneMask kAllLanes = 0xFFFFu;

#if BOUNDCHECK_SIM_AVX512

struct Pd {
  __m512d lo, hi;
};
struct Pu {
  __m512i lo, hi;
};

BC_PACK_INLINE Pd Splat(double x) { return {_mm512_set1_pd(x), _mm512_set1_pd(x)}; }
BC_PACK_INLINE Pd Load(const double* p) { return {_mm512_loadu_pd(p), _mm512_loadu_pd(p + 8)}; }
BC_PACK_INLINE void Store(double* p, Pd a) {
  _mm512_storeu_pd(p, a.lo);
  _mm512_storeu_pd(p + 8, a.hi);
}
BC_PACK_INLINE Pd operator+(Pd a, Pd b) { return {_mm512_add_pd(a.lo, b.lo), _mm512_add_pd(a.hi, b.hi)}; }
BC_PACK_INLINE Pd operator-(Pd a, Pd b) { return {_mm512_sub_pd(a.lo, b.lo), _mm512_sub_pd(a.hi, b.hi)}; }
BC_PACK_INLINE Pd operator*(Pd a, Pd b) { return {_mm512_mul_pd(a.lo, b.lo), _mm512_mul_pd(a.hi, b.hi)}; }
BC_PACK_INLINE Pd operator/(Pd a, Pd b) { return {_mm512_div_pd(a.lo, b.lo), _mm512_div_pd(a.hi, b.hi)}; }
BC_PACK_INLINE Pd operator-(Pd a) {
  const __m512i s = _mm512_set1_epi64(static_cast<long long>(0x8000000000000000ull));
  return {_mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a.lo), s)),
          _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a.hi), s))};
}
// fma(a, b, c) = a b + c rounded once (std::fma).
BC_PACK_INLINE Pd Fma(Pd a, Pd b, Pd c) {
  return {_mm512_fmadd_pd(a.lo, b.lo, c.lo), _mm512_fmadd_pd(a.hi, b.hi, c.hi)};
}
// (maskz forms with a full mask here and in Max, MulLow32, Shr, Shl: GCC 12 warns
// about the _mm512_undefined_* inside the plain intrinsics, PR 105593; same
// instructions)
BC_PACK_INLINE Pd Sqrt(Pd a) { return {_mm512_maskz_sqrt_pd(0xFF, a.lo), _mm512_maskz_sqrt_pd(0xFF, a.hi)}; }
// std::max(a, b) = (a < b) ? b : a, also for NaN and signed zeros (MAXPD(x, y)
// returns y unless x > y).
BC_PACK_INLINE Pd Max(Pd a, Pd b) { return {_mm512_maskz_max_pd(0xFF, b.lo, a.lo), _mm512_maskz_max_pd(0xFF, b.hi, a.hi)}; }
BC_PACK_INLINE Pd Abs(Pd a) { return {_mm512_abs_pd(a.lo), _mm512_abs_pd(a.hi)}; }

#define BC_PACK_CMP(name, pred)                                                  \
  BC_PACK_INLINE LaneMask name(Pd a, Pd b) {                                     \
    return static_cast<LaneMask>(_mm512_cmp_pd_mask(a.lo, b.lo, pred)) |        \
           (static_cast<LaneMask>(_mm512_cmp_pd_mask(a.hi, b.hi, pred)) << 8);  \
  }
BC_PACK_CMP(Less, _CMP_LT_OQ)        // a < b (false for NaN)
BC_PACK_CMP(LessEq, _CMP_LE_OQ)      // a <= b
BC_PACK_CMP(Greater, _CMP_GT_OQ)     // a > b
BC_PACK_CMP(NotLessEq, _CMP_NLE_UQ)  // !(a <= b) (true for NaN)
#undef BC_PACK_CMP

// m ? a : b per lane.
BC_PACK_INLINE Pd Select(LaneMask m, Pd a, Pd b) {
  return {_mm512_mask_blend_pd(static_cast<__mmask8>(m), b.lo, a.lo),
          _mm512_mask_blend_pd(static_cast<__mmask8>(m >> 8), b.hi, a.hi)};
}

BC_PACK_INLINE Pu SplatU(std::uint64_t x) {
  return {_mm512_set1_epi64(static_cast<long long>(x)), _mm512_set1_epi64(static_cast<long long>(x))};
}
BC_PACK_INLINE Pu LoadU(const std::uint64_t* p) {
  return {_mm512_loadu_si512(p), _mm512_loadu_si512(p + 8)};
}
BC_PACK_INLINE void StoreU(std::uint64_t* p, Pu a) {
  _mm512_storeu_si512(p, a.lo);
  _mm512_storeu_si512(p + 8, a.hi);
}
BC_PACK_INLINE Pu operator+(Pu a, Pu b) { return {_mm512_add_epi64(a.lo, b.lo), _mm512_add_epi64(a.hi, b.hi)}; }
BC_PACK_INLINE Pu operator-(Pu a, Pu b) { return {_mm512_sub_epi64(a.lo, b.lo), _mm512_sub_epi64(a.hi, b.hi)}; }
BC_PACK_INLINE Pu operator^(Pu a, Pu b) { return {_mm512_xor_si512(a.lo, b.lo), _mm512_xor_si512(a.hi, b.hi)}; }
BC_PACK_INLINE Pu operator&(Pu a, Pu b) { return {_mm512_and_si512(a.lo, b.lo), _mm512_and_si512(a.hi, b.hi)}; }
BC_PACK_INLINE Pu operator|(Pu a, Pu b) { return {_mm512_or_si512(a.lo, b.lo), _mm512_or_si512(a.hi, b.hi)}; }
// a ^ b ^ c
BC_PACK_INLINE Pu Xor3(Pu a, Pu b, Pu c) {
  return {_mm512_ternarylogic_epi64(a.lo, b.lo, c.lo, 0x96), _mm512_ternarylogic_epi64(a.hi, b.hi, c.hi, 0x96)};
}
template <int S>
BC_PACK_INLINE Pu Shr(Pu a) {
  return {_mm512_maskz_srli_epi64(0xFF, a.lo, S), _mm512_maskz_srli_epi64(0xFF, a.hi, S)};
}
template <int S>
BC_PACK_INLINE Pu Shl(Pu a) {
  return {_mm512_maskz_slli_epi64(0xFF, a.lo, S), _mm512_maskz_slli_epi64(0xFF, a.hi, S)};
}
// (a mod 2^32) (b mod 2^32), the full 64-bit product.
BC_PACK_INLINE Pu MulLow32(Pu a, Pu b) {
  return {_mm512_maskz_mul_epu32(0xFF, a.lo, b.lo), _mm512_maskz_mul_epu32(0xFF, a.hi, b.hi)};
}
// a > b as unsigned 64-bit integers.
BC_PACK_INLINE LaneMask GreaterU(Pu a, Pu b) {
  return static_cast<LaneMask>(_mm512_cmpgt_epu64_mask(a.lo, b.lo)) |
         (static_cast<LaneMask>(_mm512_cmpgt_epu64_mask(a.hi, b.hi)) << 8);
}
BC_PACK_INLINE Pu SelectU(LaneMask m, Pu a, Pu b) {
  return {_mm512_mask_blend_epi64(static_cast<__mmask8>(m), b.lo, a.lo),
          _mm512_mask_blend_epi64(static_cast<__mmask8>(m >> 8), b.hi, a.hi)};
}
// static_cast<double>(static_cast<std::int64_t>(a)) per lane.
BC_PACK_INLINE Pd ToDouble(Pu a) { return {_mm512_cvtepi64_pd(a.lo), _mm512_cvtepi64_pd(a.hi)}; }
BC_PACK_INLINE Pu AsBits(Pd a) { return {_mm512_castpd_si512(a.lo), _mm512_castpd_si512(a.hi)}; }
BC_PACK_INLINE Pd FromBits(Pu a) { return {_mm512_castsi512_pd(a.lo), _mm512_castsi512_pd(a.hi)}; }

#else  // portable backend: loops over the 16 lanes

struct alignas(64) Pd {
  double v[kPackLanes];
};
struct alignas(64) Pu {
  std::uint64_t v[kPackLanes];
};

#define BC_PACK_FOR _Pragma("GCC ivdep") for (int l = 0; l < kPackLanes; ++l)

BC_PACK_INLINE Pd Splat(double x) {
  Pd r;
  BC_PACK_FOR r.v[l] = x;
  return r;
}
BC_PACK_INLINE Pd Load(const double* p) {
  Pd r;
  std::memcpy(r.v, p, sizeof r.v);
  return r;
}
BC_PACK_INLINE void Store(double* p, Pd a) { std::memcpy(p, a.v, sizeof a.v); }
#define BC_PACK_BIN(op)                             \
  BC_PACK_INLINE Pd operator op(Pd a, Pd b) {       \
    Pd r;                                           \
    BC_PACK_FOR r.v[l] = a.v[l] op b.v[l];          \
    return r;                                       \
  }
BC_PACK_BIN(+)
BC_PACK_BIN(-)
BC_PACK_BIN(*)
BC_PACK_BIN(/)
#undef BC_PACK_BIN
BC_PACK_INLINE Pd operator-(Pd a) {
  Pd r;
  BC_PACK_FOR r.v[l] = -a.v[l];
  return r;
}
BC_PACK_INLINE Pd Fma(Pd a, Pd b, Pd c) {
  Pd r;
  BC_PACK_FOR r.v[l] = std::fma(a.v[l], b.v[l], c.v[l]);
  return r;
}
BC_PACK_INLINE Pd Sqrt(Pd a) {
  Pd r;
  BC_PACK_FOR r.v[l] = std::sqrt(a.v[l]);
  return r;
}
BC_PACK_INLINE Pd Max(Pd a, Pd b) {
  Pd r;
  BC_PACK_FOR r.v[l] = (a.v[l] < b.v[l]) ? b.v[l] : a.v[l];
  return r;
}
BC_PACK_INLINE Pd Abs(Pd a) {
  Pd r;
  BC_PACK_FOR r.v[l] = std::fabs(a.v[l]);
  return r;
}
#define BC_PACK_CMP(name, expr)                                   \
  BC_PACK_INLINE LaneMask name(Pd a, Pd b) {                      \
    LaneMask m = 0;                                               \
    for (int l = 0; l < kPackLanes; ++l) {                        \
      const double x = a.v[l], y = b.v[l];                        \
      m |= static_cast<LaneMask>(expr) << l;                      \
    }                                                             \
    return m;                                                     \
  }
BC_PACK_CMP(Less, x < y)
BC_PACK_CMP(LessEq, x <= y)
BC_PACK_CMP(Greater, x > y)
BC_PACK_CMP(NotLessEq, !(x <= y))
#undef BC_PACK_CMP
BC_PACK_INLINE Pd Select(LaneMask m, Pd a, Pd b) {
  Pd r;
  BC_PACK_FOR r.v[l] = ((m >> l) & 1u) ? a.v[l] : b.v[l];
  return r;
}

BC_PACK_INLINE Pu SplatU(std::uint64_t x) {
  Pu r;
  BC_PACK_FOR r.v[l] = x;
  return r;
}
BC_PACK_INLINE Pu LoadU(const std::uint64_t* p) {
  Pu r;
  std::memcpy(r.v, p, sizeof r.v);
  return r;
}
BC_PACK_INLINE void StoreU(std::uint64_t* p, Pu a) { std::memcpy(p, a.v, sizeof a.v); }
#define BC_PACKU_BIN(op)                            \
  BC_PACK_INLINE Pu operator op(Pu a, Pu b) {       \
    Pu r;                                           \
    BC_PACK_FOR r.v[l] = a.v[l] op b.v[l];          \
    return r;                                       \
  }
BC_PACKU_BIN(+)
BC_PACKU_BIN(-)
BC_PACKU_BIN(^)
BC_PACKU_BIN(&)
BC_PACKU_BIN(|)
#undef BC_PACKU_BIN
BC_PACK_INLINE Pu Xor3(Pu a, Pu b, Pu c) { return a ^ b ^ c; }
template <int S>
BC_PACK_INLINE Pu Shr(Pu a) {
  Pu r;
  BC_PACK_FOR r.v[l] = a.v[l] >> S;
  return r;
}
template <int S>
BC_PACK_INLINE Pu Shl(Pu a) {
  Pu r;
  BC_PACK_FOR r.v[l] = a.v[l] << S;
  return r;
}
BC_PACK_INLINE Pu MulLow32(Pu a, Pu b) {
  Pu r;
  BC_PACK_FOR r.v[l] = (a.v[l] & 0xFFFFFFFFu) * (b.v[l] & 0xFFFFFFFFu);
  return r;
}
BC_PACK_INLINE LaneMask GreaterU(Pu a, Pu b) {
  LaneMask m = 0;
  for (int l = 0; l < kPackLanes; ++l) m |= static_cast<LaneMask>(a.v[l] > b.v[l]) << l;
  return m;
}
BC_PACK_INLINE Pu SelectU(LaneMask m, Pu a, Pu b) {
  Pu r;
  BC_PACK_FOR r.v[l] = ((m >> l) & 1u) ? a.v[l] : b.v[l];
  return r;
}
BC_PACK_INLINE Pd ToDouble(Pu a) {
  Pd r;
  BC_PACK_FOR r.v[l] = static_cast<double>(static_cast<std::int64_t>(a.v[l]));
  return r;
}
BC_PACK_INLINE Pu AsBits(Pd a) {
  Pu r;
  std::memcpy(r.v, a.v, sizeof r.v);
  return r;
}
BC_PACK_INLINE Pd FromBits(Pu a) {
  Pd r;
  std::memcpy(r.v, a.v, sizeof r.v);
  return r;
}
#undef BC_PACK_FOR

#endif

BC_PACK_INLINE Pd operator+(Pd a, double b) { return a + Splat(b); }
BC_PACK_INLINE Pd operator-(Pd a, double b) { return a - Splat(b); }
BC_PACK_INLINE Pd operator*(Pd a, double b) { return a * Splat(b); }
BC_PACK_INLINE Pd operator*(double a, Pd b) { return Splat(a) * b; }
BC_PACK_INLINE Pd Fma(Pd a, double b, Pd c) { return Fma(a, Splat(b), c); }
BC_PACK_INLINE Pd Fma(double a, Pd b, Pd c) { return Fma(Splat(a), b, c); }
BC_PACK_INLINE Pd Zero() { return Splat(0.0); }

// Lane access (for per-lane fallbacks and records). Pd is 16 contiguous doubles.
BC_PACK_INLINE double* Lanes(Pd& a) { return reinterpret_cast<double*>(&a); }
BC_PACK_INLINE const double* Lanes(const Pd& a) { return reinterpret_cast<const double*>(&a); }
BC_PACK_INLINE std::uint64_t* LanesU(Pu& a) { return reinterpret_cast<std::uint64_t*>(&a); }
BC_PACK_INLINE const std::uint64_t* LanesU(const Pu& a) { return reinterpret_cast<const std::uint64_t*>(&a); }
static_assert(sizeof(Pd) == kPackLanes * sizeof(double) && sizeof(Pu) == kPackLanes * sizeof(std::uint64_t));

}  // namespace boundcheck::sim::detail
