#pragma once
// Internal to lib/sim: the random stream and the variates of lib/sim/philox.h,
// lib/sim/variates.h and lib/sim/random_stream.h for 16 trials at once (packs of
// lib/sim/detail/lanes.h). Each function is its scalar twin operation for operation, so
// every lane gets the scalar function's bits (tested bit for bit in
// tests/lib/sim_lanes_test.cc). Philox words travel in the low 32 bits of 64-bit
// lanes, which is what the 32 x 32 -> 64 multiply (VPMULUDQ) and the conversions
// to double want.

#include <cstdint>

#include "lib/sim/detail/lanes.h"
#include "lib/sim/philox.h"
#include "lib/sim/variates.h"

namespace boundcheck::sim::detail {
inline namespace BOUNDCHECK_SIM_ISA_NS {  // lib/sim/detail/lanes.h

// Philox4x32-10 of (key, counter (w0, w1, trial_lo, trial_hi)) for 16 trials and
// a common (w0, w1), i.e. one block of one step (lib/sim/philox.h). The trial
// words are fixed per group, so the lane part of round 1 is precomputed.
class PackPhilox {
 public:
  PackPhilox() = default;
  PackPhilox(std::uint32_t key0, std::uint32_t key1, const std::uint64_t* trial_lo,
             const std::uint64_t* trial_hi) {
    std::uint32_t k0 = key0, k1 = key1;
    for (int r = 0; r < kPhiloxRounds; ++r) {
      k0_[r] = k0;
      k1_[r] = k1;
      k0 += kPhiloxW0;
      k1 += kPhiloxW1;
    }
    const Pu lo = LoadU(trial_lo);
    StoreU(trial_hi_, LoadU(trial_hi));
    const Pu p1 = MulLow32(lo, SplatU(kPhiloxM1));
    StoreU(p1_, p1);
    StoreU(p1_hi_, Shr<32>(p1));
  }

  // out[r] = word r (in the low 32 bits, upper bits 0) for every lane.
  BC_PACK_INLINE void Block(std::uint32_t w0, std::uint32_t w1, Pu out[4]) const {
    // Round 1: x0 = w0 and x1 = w1 are the same in every lane.
    const std::uint64_t p0 = static_cast<std::uint64_t>(kPhiloxM0) * w0;
    Pu x0 = LoadU(p1_hi_) ^ SplatU(static_cast<std::uint32_t>(w1 ^ k0_[0]));
    Pu x1 = LoadU(p1_);
    Pu x2 = LoadU(trial_hi_) ^ SplatU(static_cast<std::uint32_t>(static_cast<std::uint32_t>(p0 >> 32) ^ k1_[0]));
    Pu x3 = SplatU(p0);
    const Pu m0 = SplatU(kPhiloxM0), m1 = SplatU(kPhiloxM1);
    // Upper 32 bits of x1, x3 (and so of x0, x2) carry junk from the products;
    // MulLow32 ignores them and the output is masked.
#pragma GCC unroll 10
    for (int r = 1; r < kPhiloxRounds; ++r) {
      const Pu q0 = MulLow32(x0, m0);
      const Pu q1 = MulLow32(x2, m1);
      x0 = Xor3(Shr<32>(q1), x1, SplatU(k0_[r]));
      x2 = Xor3(Shr<32>(q0), x3, SplatU(k1_[r]));
      x1 = q1;
      x3 = q0;
    }
    const Pu mask = SplatU(0xFFFFFFFFull);
    out[0] = x0 & mask;
    out[1] = x1 & mask;
    out[2] = x2 & mask;
    out[3] = x3 & mask;
  }

 private:
  std::uint32_t k0_[kPhiloxRounds] = {}, k1_[kPhiloxRounds] = {};
  alignas(64) std::uint64_t trial_hi_[kPackLanes] = {};
  alignas(64) std::uint64_t p1_[kPackLanes] = {};     // M1 trial_lo (64 bits)
  alignas(64) std::uint64_t p1_hi_[kPackLanes] = {};  // its upper 32 bits
};

// Uniform53(hi, lo) of lib/sim/variates.h.
// variates::Horner on packs: the polynomials of lib/sim/variates.h lane by lane.
struct PackArith {
  BC_PACK_INLINE static Pd Fma(Pd a, Pd b, Pd c) { return detail::Fma(a, b, c); }
  BC_PACK_INLINE static Pd Splat(double v) { return detail::Splat(v); }
};

BC_PACK_INLINE Pd PackUniform53(Pu hi, Pu lo) {
  const Pu v = Shl<21>(hi) | Shr<11>(lo);
  return (ToDouble(v) + 1.0) * 0x1p-53;
}
BC_PACK_INLINE Pd PackUniformOpen32(Pu w) { return (ToDouble(w) + 0.5) * 0x1p-32; }
BC_PACK_INLINE Pd PackUniformSigned32(Pu w) { return (ToDouble(w) + 0.5) * 0x1p-31 - 1.0; }

// LogPositive of lib/sim/variates.h.
BC_PACK_INLINE Pd PackLogPositive(Pd x) {
  using variates::kLn2Hi, variates::kLn2Lo;
  const Pu bits = AsBits(x);
  const Pu e = Shr<52>(bits) - SplatU(1023);
  const Pu mant = bits & SplatU(0x000FFFFFFFFFFFFFull);
  const LaneMask big = GreaterU(mant, SplatU(0x6A09E667F3BCCull));
  const Pu bigu = SelectU(big, SplatU(1), SplatU(0));
  const Pd m = FromBits(mant | Shl<52>(SplatU(0x3FFull) - bigu));
  const Pd ed = ToDouble(e + bigu);
  const Pd f = m - 1.0;
  const Pd s = f / (f + 2.0);
  const Pd s2 = s * s;
  const Pd p = variates::Horner<PackArith>(s2, variates::kAtanhSeries);
  const Pd two_s = s * 2.0;
  const Pd log_m = Fma(two_s * s2, p, two_s);
  return Fma(ed, Splat(kLn2Hi), Fma(ed, Splat(kLn2Lo), log_m));
}

// SinCosAngle of lib/sim/variates.h (w in the low 32 bits).
BC_PACK_INLINE void PackSinCosAngle(Pu w, Pd* cos_out, Pd* sin_out) {
  using variates::kHalfPi;
  const Pu k = Shr<30>(w + SplatU(std::uint64_t{1} << 29));
  const Pd f = (ToDouble(w - Shl<30>(k)) + 0.5) * 0x1p-30;
  const Pd a = f * kHalfPi;
  const Pd a2 = a * a;
  const Pd ps = variates::Horner<PackArith>(a2, variates::kSinTaylor);
  const Pd s = Fma(a * a2, ps, a);
  const Pd pc = variates::Horner<PackArith>(a2, variates::kCosTaylor);
  const Pd c = Fma(-a2, pc, Splat(1.0));
  // q = k mod 4 quarter turns: 0: (c, s); 1: (-s, c); 2: (-c, -s); 3: (s, -c).
  const Pu q = k & SplatU(3);
  const LaneMask odd = GreaterU(q & SplatU(1), SplatU(0));
  const Pu cb = AsBits(c), sb = AsBits(s);
  const Pu xb = SelectU(odd, sb, cb);
  const Pu yb = SelectU(odd, cb, sb);
  const Pu neg_x = Shl<62>((q + SplatU(1)) & SplatU(2));
  const Pu neg_y = Shl<62>(q & SplatU(2));
  *cos_out = FromBits(xb ^ neg_x);
  *sin_out = FromBits(yb ^ neg_y);
}

// BoxMuller of lib/sim/variates.h.
BC_PACK_INLINE void PackBoxMuller(Pu hi, Pu lo, Pu angle, Pd* z0, Pd* z1) {
  const Pd r = Sqrt(PackLogPositive(PackUniform53(hi, lo)) * -2.0);
  Pd c, s;
  PackSinCosAngle(angle, &c, &s);
  *z0 = r * c;
  *z1 = r * s;
}

// ExcitationM1 / ExcitationM2 of lib/sim/random_stream.h.
BC_PACK_INLINE Pd PackExcitationM1(Pu w, double C) { return Splat(C) * PackUniformSigned32(w); }
BC_PACK_INLINE void PackExcitationM2(Pu w_radius, Pu w_angle, double C, Pd* v0, Pd* v1) {
  const Pd r = Splat(C) * Sqrt(PackUniformOpen32(w_radius));
  Pd c, s;
  PackSinCosAngle(w_angle, &c, &s);
  *v0 = r * c;
  *v1 = r * s;
}

}  // inline namespace BOUNDCHECK_SIM_ISA_NS
}  // namespace boundcheck::sim::detail
