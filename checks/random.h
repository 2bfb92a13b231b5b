#pragma once
// Portable random draws for the checks: every random choice of a check derives
// from (seed, claim label, stream index) only (docs/checker.md, Reproducibility),
// through StreamSeed. The standard library's distributions are not bit-exact across
// implementations, so none is used in lib/, bounds/ or checks/: the transforms are
// written here, on top of one of two bit-exact engines:
//   PhiloxRng    the project's counter-based Philox4x32-10 (lib/sim/philox.h): block b
//                of stream `seed` is Philox(key = seed, counter = (b lo, b hi, 0, 2^31)).
//                The probability and BMSB checks draw from it, like the simulator.
//   PortableRng  std::mt19937_64 (the adversarial searches of the deterministic checks).

#include <cmath>
#include <cstdint>
#include <random>
#include <string_view>

#include <Eigen/Dense>

#include "lib/sim/philox.h"

namespace boundcheck::checks {

// SplitMix64's finaliser: decorrelates seeds that differ in a few bits.
inline std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The seed of stream `index` of the check `label`: FNV-1a of the label mixed with
// `seed` and `index` by SplitMix64 (checks/random.cc).
std::uint64_t StreamSeed(std::uint64_t seed, std::string_view label, std::uint64_t index);

// 64-bit words from Philox4x32-10 keyed by `seed`, counter (b lo, b hi, 0, 2^31) for
// block b = 0, 1, ...: two words per block. Counter word 3 has its top bit set, which
// the simulator's layout (word 3 = trial div 2^32 < 2^31) never does, so these streams
// never coincide with a simulated trial's.
class PhiloxEngine {
 public:
  explicit PhiloxEngine(std::uint64_t seed) : seed_(seed) {}
  std::uint64_t operator()() {
    if (used_ == 2) {
      std::uint32_t out[4];
      sim::Philox4x32(static_cast<std::uint32_t>(block_), static_cast<std::uint32_t>(block_ >> 32),
                      0u, kTag, static_cast<std::uint32_t>(seed_),
                      static_cast<std::uint32_t>(seed_ >> 32), out);
      ++block_;
      words_[0] = (static_cast<std::uint64_t>(out[0]) << 32) | out[1];
      words_[1] = (static_cast<std::uint64_t>(out[2]) << 32) | out[3];
      used_ = 0;
    }
    return words_[used_++];
  }

 private:
  static constexpr std::uint32_t kTag = 0x8000'0000u;
  std::uint64_t seed_;
  std::uint64_t block_ = 0;
  std::uint64_t words_[2] = {0, 0};
  int used_ = 2;
};

// Uniform, normal and integer draws from a 64-bit engine, identical on every platform.
template <typename Engine>
class BasicRng {
 public:
  explicit BasicRng(std::uint64_t seed) : engine_(seed) {}
  // Uniform on (0, 1): the top 53 bits, centred in their cell (never 0 or 1).
  double Uniform01() { return (static_cast<double>(engine_() >> 11) + 0.5) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }
  // Standard normal by Box-Muller (the cosine branch).
  double Normal() {
    const double u1 = Uniform01(), u2 = Uniform01();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // i.i.d. standard normal entries, column by column.
  Eigen::MatrixXd Gaussian(int rows, int cols) {
    Eigen::MatrixXd M(rows, cols);
    for (int j = 0; j < cols; ++j) {
      for (int i = 0; i < rows; ++i) M(i, j) = Normal();
    }
    return M;
  }
  // Uniform on {lo, ..., hi} (lo <= hi), without bias: the 64-bit words above the largest
  // multiple of the range are rejected, then the remainder is taken.
  std::int64_t UniformInt(std::int64_t lo, std::int64_t hi) {
    const std::uint64_t range = static_cast<std::uint64_t>(hi - lo) + 1u;
    if (range == 0) return lo + static_cast<std::int64_t>(engine_());  // the full 2^64
    constexpr std::uint64_t kMax = ~std::uint64_t{0};
    const std::uint64_t limit = kMax - (kMax % range + 1u) % range;  // 2^64 mod range rejected
    std::uint64_t x = engine_();
    while (x > limit) x = engine_();
    return lo + static_cast<std::int64_t>(x % range);
  }

 private:
  Engine engine_;
};

using PhiloxRng = BasicRng<PhiloxEngine>;
using PortableRng = BasicRng<std::mt19937_64>;

}  // namespace boundcheck::checks
