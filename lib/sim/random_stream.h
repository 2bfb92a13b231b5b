#pragma once
// The random stream of one Monte Carlo trial and the draws of one step.
//
// A trial's stream is the Philox4x32-10 function of lib/sim/philox.h keyed by
// the seed, with the trial index in the counter: a function of (seed, trial)
// only. Step t of trial i uses the words omega_0, omega_1, ... of blocks
// j = 0, 1, ... (omega_{4j+r} = word r of block j), in this order:
//   W_t: ceil(n/2) Box-Muller pairs (lib/sim/variates.h), pair p from words
//        3p, 3p+1, 3p+2, giving z_{2p}, z_{2p+1} (the last one dropped for odd
//        n); W_t = L_W z with L_W the lower Cholesky factor of Sigma_W.
//   V_t (alg:control-algorithm; uniform on the closed C-ball, ERRATA F10), from
//        word o = 3 ceil(n/2) on:
//          m = 1: V = C UniformSigned32(omega_o)                 (Uniform(-C, C))
//          m = 2: V = C sqrt(UniformOpen32(omega_o)) (cos, sin)(Angle(omega_{o+1}))
//          m >= 3: y = ceil(m/2) Box-Muller pairs from omega_o.., then
//                  V = C UniformOpen32(omega_{o'})^{1/m} y / |y|.
//   Student-t W (outside assump:disturbance): W_t = L_W z sqrt((nu - 2) / Q),
//        Q ~ chi^2_nu = 2 Gamma(nu/2), by Marsaglia and Tsang (2000) from the
//        auxiliary blocks j = 128, 129, ... of step t (one block per attempt:
//        words 0-2 a Box-Muller normal (cos part), word 3 a uniform).
// Consequence: W_t of a trial is the same in every mode (the uncontrolled run
// uses common random numbers with the controlled one).

#include <cstdint>

#include <Eigen/Dense>

#include "lib/problem.h"
#include "lib/sim/philox.h"

namespace boundcheck::sim {

// Where the words of one step go.
struct StepLayout {
  int n = 0;
  int m = 0;
  bool draw_v = true;  // false in the uncontrolled mode: U = 0, no V drawn
  int w_words = 0;     // 3 ceil(n/2)
  int v_words = 0;     // 1, 2, or 3 ceil(m/2) + 1 (0 when !draw_v)
  int blocks = 0;      // ceil((w_words + v_words) / 4) Philox blocks per step

  static StepLayout For(int n, int m, bool draw_v);
  int words() const { return w_words + v_words; }
};

class TrialStream {
 public:
  TrialStream(std::uint64_t seed, std::int64_t trial);

  // Block j of step t: out[0..3].
  void Block(std::int64_t t, std::uint32_t j, std::uint32_t out[4]) const;
  // The first 4 * blocks words of step t (blocks 0 .. blocks-1).
  void MainWords(std::int64_t t, int blocks, std::uint32_t* out) const;

  std::uint64_t seed() const { return seed_; }
  std::int64_t trial() const { return trial_; }
  std::uint32_t key0() const { return static_cast<std::uint32_t>(seed_); }
  std::uint32_t key1() const { return static_cast<std::uint32_t>(seed_ >> 32); }
  std::uint32_t trial_lo() const { return static_cast<std::uint32_t>(static_cast<std::uint64_t>(trial_)); }
  std::uint32_t trial_hi() const {
    return static_cast<std::uint32_t>(static_cast<std::uint64_t>(trial_) >> 32);
  }

 private:
  std::uint64_t seed_;
  std::int64_t trial_;
};

// How the laws of W and V (lib/noise_law.h) are drawn from a step's words (the
// layout above): the one place lib/sim reads problem.w_law and problem.v_law, by a
// switch over each enum with no `default:` (a law added to the enum and not drawn
// here does not compile). Used by sim::Simulate, sim::BlockMap and sim::ClosedLoop.
struct NoiseDraws {
  bool student_t = false;  // W = L_W z StudentTFactor(nu): DisturbanceLaw::kStudentT
  double dof = 0.0;        // nu (> 2) when student_t
  // V is always drawn uniform on the C-ball (ExcitationLaw::kUniformBall), the only
  // excitation law there is.
};
// Throws InputError "WHERE: ..." for a law outside the enums (never simulated as
// another) and for Student-t W with dof <= 2.
NoiseDraws NoiseDrawsOf(const Problem& problem, const char* where);

// z_0..z_{n-1} (standard normals) from the words of a step (layout above).
void StandardNormalsFromWords(const std::uint32_t* words, int n, double* z);
// V_t from the words of a step; `words` points at word 0 of the step.
void ExcitationFromWords(const std::uint32_t* words, const StepLayout& layout, double C, double* v);
// sqrt((nu - 2) / Q), Q ~ chi^2_nu, of step t (auxiliary blocks). Requires nu > 2.
// Throws NumericalError if 128 Marsaglia-Tsang attempts are all rejected
// (probability below 1e-150).
double StudentTFactor(const TrialStream& stream, std::int64_t t, double nu);

}  // namespace boundcheck::sim

#include "lib/sim/variates.h"

namespace boundcheck::sim {
// Inline forms of V for m = 1 and m = 2, shared with the vectorised kernel.
[[gnu::always_inline]] inline double ExcitationM1(std::uint32_t w, double C) { return C * UniformSigned32(w); }
[[gnu::always_inline]] inline void ExcitationM2(std::uint32_t w_radius, std::uint32_t w_angle, double C, double* v0,
                         double* v1) {
  const double r = C * std::sqrt(UniformOpen32(w_radius));
  double c, s;
  SinCosAngle(w_angle, &c, &s);
  *v0 = r * c;
  *v1 = r * s;
}
}  // namespace boundcheck::sim
