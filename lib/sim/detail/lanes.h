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
// compiler targets them; AVX2+FMA intrinsics (four 256-bit registers) when it
// targets those; otherwise plain 16-iteration loops (vectorised by the compiler as
// far as the target allows). All give the same bits. The AVX2 backend exists for
// build time as much as for speed: with the loops, GCC 12 spends over 10 minutes
// of -O3 on each fully unrolled fixed-size kernel for an AVX2 target
// (lib/sim/detail/kernel_fixed_5x2.cc), vectorising what the intrinsics state directly.

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__AVX512F__) && defined(__AVX512DQ__)
#include <immintrin.h>
#define BOUNDCHECK_SIM_AVX512 1
#define BOUNDCHECK_SIM_AVX2 0
#elif defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define BOUNDCHECK_SIM_AVX512 0
#define BOUNDCHECK_SIM_AVX2 1
#else
#define BOUNDCHECK_SIM_AVX512 0
#define BOUNDCHECK_SIM_AVX2 0
#endif

#define BC_PACK_INLINE [[gnu::always_inline]] inline

// The namespace of this translation unit's instruction set (lib/sim/detail/isa.h): the
// lane machinery is compiled once per variant (x86-64-v3 and x86-64-v4 in the default
// build, cmake/BoundcheckArch.cmake), and each variant's packs, kernels and runners
// live in an inline namespace of their own, so that the variants are distinct
// entities (Pd is four 256-bit registers in one and two 512-bit ones in the other).
// isa_base: the flags of the whole build; the others are set by CMake.
#ifndef BOUNDCHECK_SIM_ISA_NS
#define BOUNDCHECK_SIM_ISA_NS isa_base
#endif

namespace boundcheck::sim::detail {
inline namespace BOUNDCHECK_SIM_ISA_NS {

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

#elif BOUNDCHECK_SIM_AVX2  // four 256-bit registers per pack; lane l is element l % 4 of r[l / 4]

struct Pd {
  __m256d r[4];
};
struct Pu {
  __m256i r[4];
};

// Applies `expr` (in terms of the register index k) to each of the four registers.
#define BC_PACK4(T, expr)                         \
  T out;                                          \
  for (int k = 0; k < 4; ++k) out.r[k] = (expr); \
  return out

BC_PACK_INLINE Pd Splat(double x) {
  const __m256d v = _mm256_set1_pd(x);
  return {{v, v, v, v}};
}
BC_PACK_INLINE Pd Load(const double* p) { BC_PACK4(Pd, _mm256_loadu_pd(p + 4 * k)); }
BC_PACK_INLINE void Store(double* p, Pd a) {
  for (int k = 0; k < 4; ++k) _mm256_storeu_pd(p + 4 * k, a.r[k]);
}
BC_PACK_INLINE Pd operator+(Pd a, Pd b) { BC_PACK4(Pd, _mm256_add_pd(a.r[k], b.r[k])); }
BC_PACK_INLINE Pd operator-(Pd a, Pd b) { BC_PACK4(Pd, _mm256_sub_pd(a.r[k], b.r[k])); }
BC_PACK_INLINE Pd operator*(Pd a, Pd b) { BC_PACK4(Pd, _mm256_mul_pd(a.r[k], b.r[k])); }
BC_PACK_INLINE Pd operator/(Pd a, Pd b) { BC_PACK4(Pd, _mm256_div_pd(a.r[k], b.r[k])); }
BC_PACK_INLINE Pd operator-(Pd a) {
  const __m256d s = _mm256_castsi256_pd(_mm256_set1_epi64x(static_cast<long long>(0x8000000000000000ull)));
  BC_PACK4(Pd, _mm256_xor_pd(a.r[k], s));
}
// fma(a, b, c) = a b + c rounded once (std::fma).
BC_PACK_INLINE Pd Fma(Pd a, Pd b, Pd c) { BC_PACK4(Pd, _mm256_fmadd_pd(a.r[k], b.r[k], c.r[k])); }
BC_PACK_INLINE Pd Sqrt(Pd a) { BC_PACK4(Pd, _mm256_sqrt_pd(a.r[k])); }
// std::max(a, b) = (a < b) ? b : a, also for NaN and signed zeros (MAXPD(x, y)
// returns y unless x > y).
BC_PACK_INLINE Pd Max(Pd a, Pd b) { BC_PACK4(Pd, _mm256_max_pd(b.r[k], a.r[k])); }
BC_PACK_INLINE Pd Abs(Pd a) {
  const __m256d m = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7FFFFFFFFFFFFFFFll));
  BC_PACK4(Pd, _mm256_and_pd(a.r[k], m));
}

#define BC_PACK_CMP(name, pred)                                                              \
  BC_PACK_INLINE LaneMask name(Pd a, Pd b) {                                                 \
    LaneMask m = 0;                                                                          \
    for (int k = 0; k < 4; ++k)                                                              \
      m |= static_cast<LaneMask>(_mm256_movemask_pd(_mm256_cmp_pd(a.r[k], b.r[k], pred)))    \
           << (4 * k);                                                                       \
    return m;                                                                                \
  }
BC_PACK_CMP(Less, _CMP_LT_OQ)        // a < b (false for NaN)
BC_PACK_CMP(LessEq, _CMP_LE_OQ)      // a <= b
BC_PACK_CMP(Greater, _CMP_GT_OQ)     // a > b
BC_PACK_CMP(NotLessEq, _CMP_NLE_UQ)  // !(a <= b) (true for NaN)
#undef BC_PACK_CMP

// All-ones in the 64-bit elements of register k whose lane bit is set in m.
BC_PACK_INLINE __m256i MaskVector(LaneMask m, int k) {
  const __m256i bits = _mm256_setr_epi64x(1, 2, 4, 8);
  const __m256i v = _mm256_set1_epi64x(static_cast<long long>((m >> (4 * k)) & 0xFu));
  return _mm256_cmpeq_epi64(_mm256_and_si256(v, bits), bits);
}
// m ? a : b per lane.
BC_PACK_INLINE Pd Select(LaneMask m, Pd a, Pd b) {
  BC_PACK4(Pd, _mm256_blendv_pd(b.r[k], a.r[k], _mm256_castsi256_pd(MaskVector(m, k))));
}

BC_PACK_INLINE Pu SplatU(std::uint64_t x) {
  const __m256i v = _mm256_set1_epi64x(static_cast<long long>(x));
  return {{v, v, v, v}};
}
BC_PACK_INLINE Pu LoadU(const std::uint64_t* p) {
  BC_PACK4(Pu, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 4 * k)));
}
BC_PACK_INLINE void StoreU(std::uint64_t* p, Pu a) {
  for (int k = 0; k < 4; ++k) _mm256_storeu_si256(reinterpret_cast<__m256i*>(p + 4 * k), a.r[k]);
}
BC_PACK_INLINE Pu operator+(Pu a, Pu b) { BC_PACK4(Pu, _mm256_add_epi64(a.r[k], b.r[k])); }
BC_PACK_INLINE Pu operator-(Pu a, Pu b) { BC_PACK4(Pu, _mm256_sub_epi64(a.r[k], b.r[k])); }
BC_PACK_INLINE Pu operator^(Pu a, Pu b) { BC_PACK4(Pu, _mm256_xor_si256(a.r[k], b.r[k])); }
BC_PACK_INLINE Pu operator&(Pu a, Pu b) { BC_PACK4(Pu, _mm256_and_si256(a.r[k], b.r[k])); }
BC_PACK_INLINE Pu operator|(Pu a, Pu b) { BC_PACK4(Pu, _mm256_or_si256(a.r[k], b.r[k])); }
// a ^ b ^ c
BC_PACK_INLINE Pu Xor3(Pu a, Pu b, Pu c) { return a ^ b ^ c; }
template <int S>
BC_PACK_INLINE Pu Shr(Pu a) {
  BC_PACK4(Pu, _mm256_srli_epi64(a.r[k], S));
}
template <int S>
BC_PACK_INLINE Pu Shl(Pu a) {
  BC_PACK4(Pu, _mm256_slli_epi64(a.r[k], S));
}
// (a mod 2^32) (b mod 2^32), the full 64-bit product.
BC_PACK_INLINE Pu MulLow32(Pu a, Pu b) { BC_PACK4(Pu, _mm256_mul_epu32(a.r[k], b.r[k])); }
// a > b as unsigned 64-bit integers (signed compare after flipping the sign bits).
BC_PACK_INLINE LaneMask GreaterU(Pu a, Pu b) {
  const __m256i s = _mm256_set1_epi64x(static_cast<long long>(0x8000000000000000ull));
  LaneMask m = 0;
  for (int k = 0; k < 4; ++k) {
    const __m256i gt = _mm256_cmpgt_epi64(_mm256_xor_si256(a.r[k], s), _mm256_xor_si256(b.r[k], s));
    m |= static_cast<LaneMask>(_mm256_movemask_pd(_mm256_castsi256_pd(gt))) << (4 * k);
  }
  return m;
}
BC_PACK_INLINE Pu SelectU(LaneMask m, Pu a, Pu b) {
  BC_PACK4(Pu, _mm256_castpd_si256(_mm256_blendv_pd(_mm256_castsi256_pd(b.r[k]),
                                                    _mm256_castsi256_pd(a.r[k]),
                                                    _mm256_castsi256_pd(MaskVector(m, k)))));
}
// static_cast<double>(static_cast<std::int64_t>(a)) per lane, which AVX2 has no
// instruction for: a = h 2^32 + l with h the signed high half and l the unsigned low
// half; both convert exactly (2^52 + l and 2^52 + 2^31 + h are doubles whose low bits
// are l and h + 2^31), h 2^32 is exact, and the fma rounds h 2^32 + l once, to nearest
// even as the scalar conversion does (tested against it in tests/lib/sim_lanes_test.cc).
BC_PACK_INLINE Pd ToDouble(Pu a) {
  const __m256i magic = _mm256_set1_epi64x(0x4330000000000000ll);  // the bits of 2^52
  const __m256i low32 = _mm256_set1_epi64x(0xFFFFFFFFll);
  const __m256i bit31 = _mm256_set1_epi64x(0x80000000ll);
  const __m256d two52 = _mm256_set1_pd(4503599627370496.0);            // 2^52
  const __m256d two52_31 = _mm256_set1_pd(4503599627370496.0 + 2147483648.0);  // 2^52 + 2^31
  const __m256d two32 = _mm256_set1_pd(4294967296.0);
  Pd out;
  for (int k = 0; k < 4; ++k) {
    const __m256d l = _mm256_sub_pd(
        _mm256_castsi256_pd(_mm256_or_si256(_mm256_and_si256(a.r[k], low32), magic)), two52);
    const __m256i h_biased = _mm256_xor_si256(_mm256_srli_epi64(a.r[k], 32), bit31);
    const __m256d h = _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(h_biased, magic)), two52_31);
    out.r[k] = _mm256_fmadd_pd(h, two32, l);
  }
  return out;
}
BC_PACK_INLINE Pu AsBits(Pd a) { BC_PACK4(Pu, _mm256_castpd_si256(a.r[k])); }
BC_PACK_INLINE Pd FromBits(Pu a) { BC_PACK4(Pd, _mm256_castsi256_pd(a.r[k])); }
#undef BC_PACK4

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
// Lane-wise binary operators of the pack types Pd and Pu.
#define BC_PACK_BIN(T, op)                       \
  BC_PACK_INLINE T operator op(T a, T b) {       \
    T r;                                         \
    BC_PACK_FOR r.v[l] = a.v[l] op b.v[l];       \
    return r;                                    \
  }
BC_PACK_BIN(Pd, +)
BC_PACK_BIN(Pd, -)
BC_PACK_BIN(Pd, *)
BC_PACK_BIN(Pd, /)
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
BC_PACK_BIN(Pu, +)
BC_PACK_BIN(Pu, -)
BC_PACK_BIN(Pu, ^)
BC_PACK_BIN(Pu, &)
BC_PACK_BIN(Pu, |)
#undef BC_PACK_BIN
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

}  // inline namespace BOUNDCHECK_SIM_ISA_NS
}  // namespace boundcheck::sim::detail
