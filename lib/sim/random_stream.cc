#include "lib/sim/random_stream.h"

#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "lib/errors.h"
#include "lib/require.h"
#include "lib/strings.h"
#include "lib/sim/variates.h"

namespace boundcheck::sim {

StepLayout StepLayout::For(int n, int m, bool draw_v) {
  StepLayout s;
  s.n = n;
  s.m = m;
  s.draw_v = draw_v;
  s.w_words = 3 * ((n + 1) / 2);
  if (!draw_v) {
    s.v_words = 0;
  } else if (m == 1) {
    s.v_words = 1;
  } else if (m == 2) {
    s.v_words = 2;
  } else {
    s.v_words = 3 * ((m + 1) / 2) + 1;
  }
  s.blocks = (s.words() + 3) / 4;
  if (s.blocks > static_cast<int>(kAuxBlockBegin)) {
    RejectValue("StepLayout", fmt::format("the Philox blocks per step for n = {}, m = {}", n, m),
                s.blocks, fmt::format("at most {} (the blocks before the auxiliary ones)",
                                      kAuxBlockBegin));
  }
  return s;
}

NoiseDraws NoiseDrawsOf(const Problem& problem, const char* where) {
  NoiseDraws draws;
  bool w_drawn = false, v_drawn = false;
  switch (problem.w_law) {
    case DisturbanceLaw::kGaussian:
      w_drawn = true;
      break;
    case DisturbanceLaw::kStudentT:
      w_drawn = true;
      draws.student_t = true;
      draws.dof = problem.w_dof;
      if (!(draws.dof > 2.0)) RejectValue(where, "w_dof", draws.dof, "> 2 for Student-t W");
      break;
  }
  switch (problem.v_law) {
    case ExcitationLaw::kUniformBall:
      v_drawn = true;
      break;
  }
  // Only a value outside the enums (a cast) gets here undrawn: refuse it rather than
  // simulate it as another law.
  const auto names = [](const auto& laws) {
    std::vector<std::string> out;
    for (const auto& law : laws) out.emplace_back(law.name);
    return Join(out, ", ");
  };
  if (!v_drawn) {
    RejectArgument(where, "the excitation law", ToString(problem.v_law),
                   fmt::format("one the simulator draws ({})", names(kExcitationLaws)));
  }
  if (!w_drawn) {
    RejectArgument(where, "the disturbance law", ToString(problem.w_law),
                   fmt::format("one the simulator draws ({})", names(kDisturbanceLaws)));
  }
  return draws;
}

TrialStream::TrialStream(std::uint64_t seed, std::int64_t trial) : seed_(seed), trial_(trial) {
  BOUNDCHECK_ASSERT(trial >= 0, "TrialStream: trial index must be >= 0");
}

void TrialStream::Block(std::int64_t t, std::uint32_t j, std::uint32_t out[4]) const {
  BOUNDCHECK_ASSERT(t >= 0 && t < kMaxStreamSteps && j < kBlocksPerStep,
                    "TrialStream: step or block out of range");
  Philox4x32(CounterWord0(t), CounterWord1(t, j), trial_lo(), trial_hi(), key0(), key1(), out);
}

void TrialStream::MainWords(std::int64_t t, int blocks, std::uint32_t* out) const {
  for (int j = 0; j < blocks; ++j) Block(t, static_cast<std::uint32_t>(j), out + 4 * j);
}

void StandardNormalsFromWords(const std::uint32_t* words, int n, double* z) {
  for (int p = 0; 2 * p < n; ++p) {
    double z0, z1;
    BoxMuller(words[3 * p], words[3 * p + 1], words[3 * p + 2], &z0, &z1);
    z[2 * p] = z0;
    if (2 * p + 1 < n) z[2 * p + 1] = z1;
  }
}

void ExcitationFromWords(const std::uint32_t* words, const StepLayout& layout, double C,
                         double* v) {
  const std::uint32_t* w = words + layout.w_words;
  const int m = layout.m;
  if (m == 1) {
    v[0] = ExcitationM1(w[0], C);
    return;
  }
  if (m == 2) {
    ExcitationM2(w[0], w[1], C, &v[0], &v[1]);
    return;
  }
  StandardNormalsFromWords(w, m, v);
  double norm2 = 0.0;
  for (int i = 0; i < m; ++i) norm2 += v[i] * v[i];
  const double radius = C * std::pow(UniformOpen32(w[3 * ((m + 1) / 2)]), 1.0 / m);
  // |y| = 0 has probability 0 (and cannot occur: Box-Muller radii are > 0 unless
  // Uniform53 = 1 in every pair); then V = 0.
  const double scale = norm2 > 0.0 ? radius / std::sqrt(norm2) : 0.0;
  for (int i = 0; i < m; ++i) v[i] *= scale;
}

double StudentTFactor(const TrialStream& stream, std::int64_t t, double nu) {
  BOUNDCHECK_ASSERT(nu > 2.0, "StudentTFactor: nu must be > 2");
  // Q = 2 G, G ~ Gamma(k = nu/2 > 1, 1); Marsaglia and Tsang (2000).
  const double k = 0.5 * nu;
  const double d = k - 1.0 / 3.0;
  const double c = 1.0 / std::sqrt(9.0 * d);
  for (std::uint32_t j = kAuxBlockBegin; j < kBlocksPerStep; ++j) {
    std::uint32_t w[4];
    stream.Block(t, j, w);
    double x, unused;
    BoxMuller(w[0], w[1], w[2], &x, &unused);
    const double base = 1.0 + c * x;
    if (base <= 0.0) continue;
    const double v = base * base * base;
    const double u = UniformOpen32(w[3]);
    const double x2 = x * x;
    if (u < 1.0 - 0.0331 * x2 * x2 ||
        LogPositive(u) < 0.5 * x2 + d * (1.0 - v + LogPositive(v))) {
      const double q = 2.0 * d * v;
      return std::sqrt((nu - 2.0) / q);
    }
  }
  throw NumericalError("StudentTFactor: 128 Marsaglia-Tsang attempts rejected at step " +
                           std::to_string(t) + " of trial " + std::to_string(stream.trial()),
                       0.0);
}

}  // namespace boundcheck::sim
