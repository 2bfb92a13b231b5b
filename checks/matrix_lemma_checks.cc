#include "checks/matrix_lemma_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "checks/random.h"
#include "checks/registry.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/require.h"

namespace boundcheck::checks {
namespace {

// Below this |x| the direction x/|x| of lemma:unit-ball-error is not
// meaningful in floating point; such points are skipped (LHS := 0).
constexpr double kMinDirectionNorm = 1e-6;

// The perturbation radius of the inverse and unit-ball lemmas: delta in [0, sigma_min(M1)).
void RequireBelowSigmaMin(std::string_view function, double delta, double sigma,
                          std::string_view label) {
  if (!(delta >= 0.0 && delta < sigma)) {
    RejectValue(function, "delta", delta, fmt::format("in [0, sigma_min(M1)) = [0, {})", sigma),
                label);
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// Instance builders
// ---------------------------------------------------------------------------

AdversarialInstance MatrixProductInstance(std::string name, const Eigen::MatrixXd& M1,
                                          const Eigen::MatrixXd& N1, double radius_m,
                                          double radius_n) {
  if (M1.cols() != N1.rows() || M1.size() == 0 || N1.size() == 0) {
    RejectArguments("MatrixProductInstance",
                    fmt::format("M1 is {} and N1 is {}, but they must be nonempty and conformable",
                                ShapeText(M1.rows(), M1.cols()), ShapeText(N1.rows(), N1.cols())),
                    "lemma:perturb-bound-matrix-product");
  }
  RequireFinitePositive("MatrixProductInstance", "radius_m", radius_m);
  RequireFinitePositive("MatrixProductInstance", "radius_n", radius_n);
  const SpectralBallPair ball{M1, N1, radius_m, radius_n};
  const double norm_m1 = SpectralNorm(M1), norm_n1 = SpectralNorm(N1);
  AdversarialInstance inst;
  inst.name = std::move(name);
  inst.dimension = ball.dimension();
  inst.scale = (norm_m1 + radius_m) * (norm_n1 + radius_n);
  inst.evaluate = [=](const Eigen::VectorXd& z) {
    const auto [M2, N2] = ball.Decode(z);
    const double dm = SpectralNorm(M2 - M1), dn = SpectralNorm(N2 - N1);
    return LemmaSides{SpectralNorm(M2 * N2 - M1 * N1), dm * dn + norm_m1 * dn + norm_n1 * dm};
  };
  inst.point = [=](const Eigen::VectorXd& z) { return ball.Point(z); };
  inst.point_note = ball.PointNote();
  return inst;
}

AdversarialInstance MatrixInverseInstance(std::string name, const Eigen::MatrixXd& M1,
                                          double delta) {
  RequireSquare("MatrixInverseInstance", "M1", M1, "lemma:perturb-bound-matrix-inverse");
  const double sigma = SigmaMin(M1);
  RequireBelowSigmaMin("MatrixInverseInstance", delta, sigma, "lemma:perturb-bound-matrix-inverse");
  const Eigen::MatrixXd M1_inv = M1.inverse();
  const double norm_inv = SpectralNorm(M1_inv);
  const double rhs = norm_inv * norm_inv * delta / (1.0 - norm_inv * delta);
  AdversarialInstance inst;
  inst.name = std::move(name);
  inst.dimension = static_cast<int>(M1.size() + 1);
  inst.scale = norm_inv + rhs;
  inst.evaluate = [=](const Eigen::VectorXd& z) {
    const Eigen::MatrixXd M2 = PointInSpectralBall(M1, delta, z);
    // M2 is nonsingular: sigma_min(M2) >= sigma_min(M1) - delta > 0.
    const Eigen::MatrixXd M2_inv = M2.fullPivLu().inverse();
    return LemmaSides{SpectralNorm(M2_inv - M1_inv), rhs};
  };
  inst.point = [=](const Eigen::VectorXd& z) {
    return Vectorize(PointInSpectralBall(M1, delta, z));
  };
  inst.point_note = fmt::format("vec(M2), column-major, {}x{}", M1.rows(), M1.cols());
  return inst;
}

AdversarialInstance SatFuncInstance(std::string name, double r, int d, double box) {
  RequireFinitePositive("SatFuncInstance", "r", r);
  RequireFinitePositive("SatFuncInstance", "box", box);
  RequireAtLeast("SatFuncInstance", "d", d, 1);
  AdversarialInstance inst;
  inst.name = std::move(name);
  inst.dimension = 2 * d;
  inst.scale = r;
  inst.evaluate = [=](const Eigen::VectorXd& z) {
    const Eigen::VectorXd x1 = box * z.head(d), x2 = box * z.tail(d);
    const double lhs = (Sat(x2, r) - Sat(x1, r)).norm();
    double rhs = (x2 - x1).norm();  // the bound for all x1, x2
    const double n1 = x1.norm(), n2 = x2.norm();
    if (n1 > r && n2 > r) rhs = std::min(rhs, r * (x2 / n2 - x1 / n1).norm());
    return LemmaSides{lhs, rhs};
  };
  inst.point = [=](const Eigen::VectorXd& z) { return Eigen::VectorXd(box * z); };
  inst.point_note = fmt::format("[x1; x2], each in R^{}, r = {:g}", d, r);
  return inst;
}

AdversarialInstance UnitBallInstance(std::string name, const Eigen::MatrixXd& M1, double delta) {
  if (M1.size() == 0) {
    RejectArgument("UnitBallInstance", "M1", "empty", "nonempty", "lemma:unit-ball-error");
  }
  const double sigma = SigmaMin(M1);
  RequireGreater("UnitBallInstance", "sigma_min(M1)", sigma, 0.0, "lemma:unit-ball-error");
  RequireBelowSigmaMin("UnitBallInstance", delta, sigma, "lemma:unit-ball-error");
  const Eigen::Index pm = M1.size() + 1;
  const auto d2 = M1.cols();
  const double rhs = 2.0 * delta / (sigma - delta);
  AdversarialInstance inst;
  inst.name = std::move(name);
  inst.dimension = static_cast<int>(pm + d2);
  inst.scale = 1.0;  // the LHS is a distance between unit vectors
  inst.evaluate = [=](const Eigen::VectorXd& z) {
    const Eigen::VectorXd x = z.tail(d2);
    if (x.norm() < kMinDirectionNorm) return LemmaSides{0.0, rhs};
    const Eigen::MatrixXd M2 = PointInSpectralBall(M1, delta, z.head(pm));
    const Eigen::VectorXd a = M1 * x, b = M2 * x;
    if (a.norm() == 0.0 || b.norm() == 0.0) {
      return LemmaSides{std::numeric_limits<double>::quiet_NaN(), rhs};  // undefined direction
    }
    return LemmaSides{(b / b.norm() - a / a.norm()).norm(), rhs};
  };
  inst.point = [=](const Eigen::VectorXd& z) {
    const Eigen::MatrixXd M2 = PointInSpectralBall(M1, delta, z.head(pm));
    Eigen::VectorXd p(M2.size() + d2);
    p << Vectorize(M2), z.tail(d2);
    return p;
  };
  inst.point_note = fmt::format("[vec(M2) (column-major, {}x{}); x]", M1.rows(), M1.cols());
  return inst;
}

// ---------------------------------------------------------------------------
// The instances of the registered checks
// ---------------------------------------------------------------------------
namespace {

// A random square matrix with sigma_min >= floor (resampled until it is).
Eigen::MatrixXd WellConditioned(PortableRng& rng, int rows, int cols, double floor) {
  for (;;) {
    Eigen::MatrixXd M = rng.Gaussian(rows, cols);
    if (SigmaMin(M) >= floor) return M;
  }
}

// Is A^kappa numerically invertible (ERRATA F5)? Then g(A, B) has full column rank.
bool HasFullColumnRank(const Eigen::MatrixXd& M) {
  return M.rows() >= M.cols() && NumericalRank(M) == M.cols();
}

}  // namespace

std::vector<AdversarialInstance> MatrixProductInstances(const CheckContext& ctx) {
  std::vector<AdversarialInstance> out;
  if (ctx.problem != nullptr) {
    const Problem& p = *ctx.problem;
    const Eigen::MatrixXd R = ReachabilityMatrix(p.A, p.B, p.kappa);
    const double nr = SpectralNorm(R);
    if (nr > 0.0) {
      // eqn:lemma-control-error-3: R2' R2'^T - R1' R1'^T.
      out.push_back(MatrixProductInstance("M1 = R_kappa(A,B), N1 = R^T (plant), radii 0.1 ||R||",
                                          R, R.transpose(), 0.1 * nr, 0.1 * nr));
      out.push_back(MatrixProductInstance("M1 = R_kappa(A,B), N1 = R^T (plant), radii ||R||", R,
                                          R.transpose(), nr, nr));
      // eqn:lemma-control-error-9: g = R^dagger A^kappa.
      const Eigen::MatrixXd Rp = PseudoInverse(R), Ak = MatrixPower(p.A, p.kappa);
      const double np = SpectralNorm(Rp), na = SpectralNorm(Ak);
      if (np > 0.0 && na > 0.0) {
        out.push_back(MatrixProductInstance(
            "M1 = R_kappa(A,B)^dagger, N1 = A^kappa (plant), radii 0.1 x norms", Rp, Ak, 0.1 * np,
            0.1 * na));
      }
    }
  }
  PortableRng rng(StreamSeed(ctx.seed, kMatrixProductLabel, 1000));
  Eigen::MatrixXd m11(1, 1), n11(1, 1);
  m11 << rng.Uniform(0.5, 2.0);
  n11 << -rng.Uniform(0.5, 2.0);
  out.push_back(MatrixProductInstance("random 1x1 scalars", m11, n11, 1.0, 1.0));
  Eigen::MatrixXd Dm = Eigen::MatrixXd::Zero(2, 2), Dn = Eigen::MatrixXd::Zero(2, 2);
  Dm.diagonal() << 2.0, 0.5;
  Dn.diagonal() << 3.0, 1.0;
  out.push_back(MatrixProductInstance("diagonal 2x2 (aligned singular vectors)", Dm, Dn, 0.5, 0.5));
  out.push_back(MatrixProductInstance("random 2x3 times 3x2", rng.Gaussian(2, 3), rng.Gaussian(3, 2),
                                      rng.Uniform(0.1, 2.0), rng.Uniform(0.1, 2.0)));
  out.push_back(MatrixProductInstance("random 3x1 times 1x2", rng.Gaussian(3, 1), rng.Gaussian(1, 2),
                                      rng.Uniform(0.1, 2.0), rng.Uniform(0.1, 2.0)));
  return out;
}

std::vector<AdversarialInstance> MatrixInverseInstances(const CheckContext& ctx) {
  std::vector<AdversarialInstance> out;
  if (ctx.problem != nullptr) {
    const Problem& p = *ctx.problem;
    const Eigen::MatrixXd R = ReachabilityMatrix(p.A, p.B, p.kappa);
    const Eigen::MatrixXd G = R * R.transpose();  // eqn:lemma-control-error-5
    const double sg = SigmaMin(G);
    if (sg > RankTolerance(G)) {
      for (double f : {0.1, 0.9}) {
        out.push_back(MatrixInverseInstance(
            fmt::format("M1 = R_kappa R_kappa^T (plant), delta = {:g} sigma_min(M1)", f), G, f * sg));
      }
    }
    const double sa = SigmaMin(p.A);
    if (sa > RankTolerance(p.A)) {
      out.push_back(MatrixInverseInstance("M1 = A (plant), delta = 0.5 sigma_min(A)", p.A, 0.5 * sa));
    }
  }
  PortableRng rng(StreamSeed(ctx.seed, kMatrixInverseLabel, 1000));
  const Eigen::MatrixXd M2x2 = WellConditioned(rng, 2, 2, 0.2);
  const Eigen::MatrixXd M3x3 = WellConditioned(rng, 3, 3, 0.2);
  out.push_back(MatrixInverseInstance("random 2x2, delta = 0.5 sigma_min", M2x2, 0.5 * SigmaMin(M2x2)));
  out.push_back(MatrixInverseInstance("random 2x2, delta = 0.95 sigma_min", M2x2,
                                      0.95 * SigmaMin(M2x2)));
  out.push_back(MatrixInverseInstance("random 3x3, delta = 0.3 sigma_min", M3x3, 0.3 * SigmaMin(M3x3)));
  return out;
}

std::vector<AdversarialInstance> SatFuncInstances(const CheckContext& ctx) {
  std::vector<AdversarialInstance> out;
  if (ctx.problem != nullptr) {
    const Problem& p = *ctx.problem;
    if (p.D() > 0.0 && p.kappa >= 1 && p.m() >= 1) {
      // eqn:lemma-control-error-13: sat_D on R^{kappa m}.
      out.push_back(SatFuncInstance(
          fmt::format("r = D = u_max - C = {:g} (plant), d = kappa m = {}", p.D(), p.kappa * p.m()),
          p.D(), p.kappa * p.m(), 3.0 * p.D()));
    }
  }
  out.push_back(SatFuncInstance("r = 0.5, d = 1", 0.5, 1, 1.5));
  out.push_back(SatFuncInstance("r = 2, d = 2", 2.0, 2, 6.0));
  out.push_back(SatFuncInstance("r = 1, d = 3", 1.0, 3, 3.0));
  return out;
}

std::vector<AdversarialInstance> UnitBallInstances(const CheckContext& ctx) {
  std::vector<AdversarialInstance> out;
  if (ctx.problem != nullptr) {
    const Problem& p = *ctx.problem;
    const Eigen::MatrixXd g = DeadbeatGain(p.A, p.B, p.kappa);  // kappa m x n
    if (HasFullColumnRank(g)) {
      const double s = SigmaMin(g);
      for (double f : {0.05, 0.5}) {
        out.push_back(UnitBallInstance(
            fmt::format("M1 = g(A,B) (plant), delta = {:g} sigma_min(M1)", f), g, f * s));
      }
    }
  }
  PortableRng rng(StreamSeed(ctx.seed, kUnitBallLabel, 1000));
  const Eigen::MatrixXd M2x2 = WellConditioned(rng, 2, 2, 0.2);
  const Eigen::MatrixXd M3x2 = WellConditioned(rng, 3, 2, 0.2);
  const Eigen::MatrixXd M3x3 = WellConditioned(rng, 3, 3, 0.2);
  out.push_back(UnitBallInstance("random 2x2, delta = 0.05 sigma_min", M2x2, 0.05 * SigmaMin(M2x2)));
  out.push_back(UnitBallInstance("random 3x2, delta = 0.2 sigma_min", M3x2, 0.2 * SigmaMin(M3x2)));
  out.push_back(UnitBallInstance("random 3x3, delta = 0.9 sigma_min", M3x3, 0.9 * SigmaMin(M3x3)));
  return out;
}

CheckResult CheckMatrixProductLemma(const CheckContext& ctx) {
  return RunAdversarialCheck(ctx, kMatrixProductLabel,
                             "Perturbation bound for a matrix product",
                             MatrixProductInstances(ctx), DefaultAdversarialBudget(ctx.size_scale));
}

CheckResult CheckMatrixInverseLemma(const CheckContext& ctx) {
  return RunAdversarialCheck(ctx, kMatrixInverseLabel,
                             "Perturbation bound for a matrix inverse",
                             MatrixInverseInstances(ctx), DefaultAdversarialBudget(ctx.size_scale));
}

CheckResult CheckSatFuncLemma(const CheckContext& ctx) {
  return RunAdversarialCheck(ctx, kSatFuncLabel, "Lipschitz bounds for the saturation sat_r",
                             SatFuncInstances(ctx), DefaultAdversarialBudget(ctx.size_scale));
}

CheckResult CheckUnitBallLemma(const CheckContext& ctx) {
  return RunAdversarialCheck(ctx, kUnitBallLabel,
                             "Perturbation bound for the direction M x / |M x|",
                             UnitBallInstances(ctx), DefaultAdversarialBudget(ctx.size_scale));
}

void RegisterMatrixLemmaChecks() {
  // Plant-free claims: checked on seeded random instances without a plant too.
  RegisterCheck({kMatrixProductLabel, "Perturbation bound for a matrix product",
                 ClaimKind::kDeterministic, CheckMatrixProductLemma, /*needs_plant=*/false});
  RegisterCheck({kMatrixInverseLabel, "Perturbation bound for a matrix inverse",
                 ClaimKind::kDeterministic, CheckMatrixInverseLemma, /*needs_plant=*/false});
  RegisterCheck({kSatFuncLabel, "Lipschitz bounds for the saturation sat_r",
                 ClaimKind::kDeterministic, CheckSatFuncLemma, /*needs_plant=*/false});
  RegisterCheck({kUnitBallLabel, "Perturbation bound for the direction M x / |M x|",
                 ClaimKind::kDeterministic, CheckUnitBallLemma, /*needs_plant=*/false});
}

}  // namespace boundcheck::checks
