#pragma once
// Philox4x32-10 (Salmon, Moraes, Dror, Shaw, "Parallel random numbers: as easy
// as 1, 2, 3", SC'11), written so that a loop over trials ("lanes") vectorises.
// The result is bit-identical to Random123's r123::Philox4x32 (tested in
// tests/lib/sim_random_test.cc). Random123 is that test's reference and the generator of
// the random digital shifts of the RQMC estimates in bounds/noise_constants.cc (PhiloxBits); the
// simulator and the checks (checks/random.h, PhiloxEngine) use this copy.
//
// How a trial's random stream is laid out (docs/simulator.md, "Random streams"):
//   key     = (seed mod 2^32, seed div 2^32)
//   counter = (t mod 2^32, (t div 2^32) + 2^24 j, i mod 2^32, i div 2^32)
// for step t (0 <= t < 2^24 * 2^32), block j (0 <= j < 256) of that step, and
// trial i. The stream of trial i is therefore a function of (seed, i) only, and
// the draws of step t are a function of (seed, i, t): any trial, any step, can
// be regenerated alone. (Philox4x32's key has only 64 bits, so the 64-bit trial
// index lives in the counter; Philox is a keyed pseudo-random function, any two
// distinct (key, counter) inputs give independent-looking outputs.)

#include <cstdint>

namespace boundcheck::sim {

inline constexpr std::uint32_t kPhiloxM0 = 0xD2511F53u;
inline constexpr std::uint32_t kPhiloxM1 = 0xCD9E8D57u;
inline constexpr std::uint32_t kPhiloxW0 = 0x9E3779B9u;
inline constexpr std::uint32_t kPhiloxW1 = 0xBB67AE85u;
inline constexpr int kPhiloxRounds = 10;

// Largest step index + 1 the counter layout can address.
inline constexpr std::int64_t kMaxStreamSteps = std::int64_t{1} << 56;
// Block indices j of a step: [0, kAuxBlockBegin) for the main draws (W, V),
// [kAuxBlockBegin, 256) for rejection sampling (Student-t mixing variable).
inline constexpr std::uint32_t kAuxBlockBegin = 128;
inline constexpr std::uint32_t kBlocksPerStep = 256;

// One Philox4x32-10 evaluation: out = Philox(key, counter).
inline void Philox4x32(std::uint32_t c0, std::uint32_t c1, std::uint32_t c2, std::uint32_t c3,
                       std::uint32_t k0, std::uint32_t k1, std::uint32_t out[4]) {
  for (int r = 0; r < kPhiloxRounds; ++r) {
    const std::uint64_t p0 = static_cast<std::uint64_t>(kPhiloxM0) * c0;
    const std::uint64_t p1 = static_cast<std::uint64_t>(kPhiloxM1) * c2;
    const std::uint32_t hi0 = static_cast<std::uint32_t>(p0 >> 32), lo0 = static_cast<std::uint32_t>(p0);
    const std::uint32_t hi1 = static_cast<std::uint32_t>(p1 >> 32), lo1 = static_cast<std::uint32_t>(p1);
    c0 = hi1 ^ c1 ^ k0;
    c1 = lo1;
    c2 = hi0 ^ c3 ^ k1;
    c3 = lo0;
    k0 += kPhiloxW0;
    k1 += kPhiloxW1;
  }
  out[0] = c0;
  out[1] = c1;
  out[2] = c2;
  out[3] = c3;
}

// The two counter words that depend on the step t and the block j.
inline std::uint32_t CounterWord0(std::int64_t t) {
  return static_cast<std::uint32_t>(static_cast<std::uint64_t>(t));
}
inline std::uint32_t CounterWord1(std::int64_t t, std::uint32_t j) {
  return static_cast<std::uint32_t>(static_cast<std::uint64_t>(t) >> 32) | (j << 24);
}

// Philox for L lanes at once (same step and block, per-lane trial words):
// out[r][l] = word r of Philox(key, (w0, w1, trial_lo[l], trial_hi[l])).
template <int L>
[[gnu::always_inline]] inline void PhiloxLanes(std::uint32_t w0, std::uint32_t w1, const std::uint32_t* trial_lo,
                        const std::uint32_t* trial_hi, std::uint32_t k0_in, std::uint32_t k1_in,
                        std::uint32_t (*out)[L]) {
#pragma GCC ivdep
  for (int l = 0; l < L; ++l) {
    std::uint32_t x0 = w0, x1 = w1, x2 = trial_lo[l], x3 = trial_hi[l], k0 = k0_in, k1 = k1_in;
#pragma GCC unroll 10
    for (int r = 0; r < kPhiloxRounds; ++r) {
      const std::uint64_t p0 = static_cast<std::uint64_t>(kPhiloxM0) * x0;
      const std::uint64_t p1 = static_cast<std::uint64_t>(kPhiloxM1) * x2;
      const std::uint32_t n0 = static_cast<std::uint32_t>(p1 >> 32) ^ x1 ^ k0;
      const std::uint32_t n2 = static_cast<std::uint32_t>(p0 >> 32) ^ x3 ^ k1;
      x1 = static_cast<std::uint32_t>(p1);
      x3 = static_cast<std::uint32_t>(p0);
      x0 = n0;
      x2 = n2;
      k0 += kPhiloxW0;
      k1 += kPhiloxW1;
    }
    out[0][l] = x0;
    out[1][l] = x1;
    out[2][l] = x2;
    out[3][l] = x3;
  }
}

}  // namespace boundcheck::sim
