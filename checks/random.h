#pragma once
// Portable random draws for the checks: every random choice of a check derives
// from (seed, claim label, stream index) only (docs/checker.md, Reproducibility).
// std::mt19937_64 is bit-exact across standard libraries; the standard
// distributions are not, so the transforms are written here.

#include <cmath>
#include <cstdint>
#include <random>
#include <string_view>

#include <Eigen/Dense>

namespace boundcheck::checks {

// SplitMix64's finaliser: decorrelates seeds that differ in a few bits.
inline std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The seed of stream `index` of the check `label`: FNV-1a of the label mixed with
// `seed` and `index` by SplitMix64.
std::uint64_t StreamSeed(std::uint64_t seed, std::string_view label, std::uint64_t index);

class PortableRng {
 public:
  explicit PortableRng(std::uint64_t seed) : engine_(seed) {}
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

 private:
  std::mt19937_64 engine_;
};

}  // namespace boundcheck::checks
