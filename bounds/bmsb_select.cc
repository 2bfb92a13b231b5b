#include "bounds/bmsb_select.h"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "bounds/stability.h"
#include "lib/constants.h"
#include "lib/errors.h"
#include "lib/require.h"

namespace boundcheck::bounds {
namespace {

bool NeedsEpsilon(BmsbTarget target) { return target != BmsbTarget::kT0; }

}  // namespace

BmsbTarget BmsbTargetFromString(std::string_view text) {
  if (const auto target = kBmsbTargetNames.Find(text)) return *target;
  RejectArgument("BmsbTargetFromString", "the target", fmt::format("\"{}\"", text),
                 fmt::format("one of {}", kBmsbTargetNames.List("\"", ", ")), "assump:bmsb");
}

EstimationInputs EstimationInputsFor(const EstimationInputs& base, int k, double gamma_x,
                                     double gamma_u, double p) {
  EstimationInputs in = base;
  in.k = k;
  in.p = p;
  const int n = base.n, m = base.m;
  in.Gamma_sb = Eigen::MatrixXd::Zero(n + m, n + m);
  in.Gamma_sb.diagonal().head(n).setConstant(gamma_x * gamma_x);
  in.Gamma_sb.diagonal().tail(m).setConstant(gamma_u * gamma_u);
  return in;
}

double BmsbTargetValue(const BmsbCertificate& cert, const BmsbTargetContext& context,
                       BmsbTarget target, double tau) {
  if (NeedsEpsilon(target) && (!context.drift || !context.epsilon)) {
    RejectArguments("BmsbTargetValue",
                    fmt::format("target \"{}\" needs eps and the drift constants, but the "
                                "context has none",
                                ToString(target)),
                    "theorem:stability-bound-all-epsilon");
  }
  RequireGreaterOrEqual("BmsbTargetValue", "tau", tau, 0.0);
  if (!(cert.p > 0.0) || cert.k < 1) return kInf;
  const EstimationInputs in =
      EstimationInputsFor(context.base, cert.k, cert.gamma_x, cert.gamma_u, cert.p);
  const FailureProbability delta = FailureProbability::FromDelta(context.delta);
  try {
    switch (target) {
      case BmsbTarget::kT0: {
        const ExactCount t0 = T0Count(delta, in);
        return t0.fits_uint64 ? static_cast<double>(t0.value) : kInf;
      }
      case BmsbTarget::kTau0Prime: {
        const ExactCount tau0 = Tau0PrimeCount(*context.epsilon, delta.Halved(), context.kappa, in);
        return std::isfinite(tau0.approx) ? tau0.approx : kInf;
      }
      case BmsbTarget::kBound: {
        const StabilityBoundParts parts =
            TheoremBoundParts(*context.epsilon, delta, context.kappa, *context.drift, in);
        const double value = parts.At(tau);
        return std::isfinite(value) ? value : kInf;
      }
    }
  } catch (const NumericalError&) {
    return kInf;  // beyond 2^64, or a margin too close to 0 to decide: not a usable candidate
  }
  return kInf;
}

BmsbSelection SelectBmsb(const Problem& problem, const BmsbTargetContext& context,
                         const BmsbSelectOptions& options) {
  const BmsbPlant plant = BmsbPlantOf(problem);  // refuses laws the certificate cannot handle
  BmsbSelection out;
  out.requested = problem.bmsb.target;
  out.target = out.requested;
  out.target_tau = problem.bmsb.target_tau;
  RequireFiniteNonnegative("SelectBmsb", "bmsb.target_tau", out.target_tau);
  if (NeedsEpsilon(out.requested) && (!context.drift || !context.epsilon)) {
    out.target = BmsbTarget::kT0;
    out.fallback_note = fmt::format(
        "target \"{}\" is undefined for this plant (eps of theorem:stability-bound-all-epsilon "
        "needs assump:large-sat-level and m_q, M_q): T0 minimised instead",
        ToString(out.requested));
  }
  if (NeedsEpsilon(out.target)) out.epsilon = context.epsilon;

  const BmsbTarget target = out.target;
  const double tau = out.target_tau;
  // T_0 reads k, gamma_x, gamma_u, p of the certificate and is non-increasing in p (the
  // right-hand side of def:T_0's condition decreases in p: c_p >= p, every log term > 0):
  // the search may evaluate candidates fast (bounds/bmsb.h), with the same result.
  BmsbOptimiseOptions optimise = options.optimise;
  if (target == BmsbTarget::kT0) optimise.target_monotone_in_p = true;
  const BmsbOptimum opt = OptimiseBmsb(
      [&](const BmsbCertificate& cert) { return BmsbTargetValue(cert, context, target, tau); },
      plant, options.k_min, options.k_max, optimise);

  out.certificate = opt.best;
  out.target_value = opt.target;
  out.estimation = EstimationInputsFor(context.base, opt.best.k, opt.best.gamma_x,
                                       opt.best.gamma_u, opt.best.p);
  out.search.evaluations = static_cast<int>(opt.log.size());
  for (const BmsbSearchStep& s : opt.log) {
    if (std::isfinite(s.target)) ++out.search.finite_evaluations;
  }
  for (std::size_t i = 0; i < opt.best_per_k.size(); ++i) {
    const BmsbCertificate& c = opt.best_per_k[i];
    BmsbSearchSummary::PerK row;
    row.k = options.k_min + static_cast<int>(i);
    row.gamma_x = c.gamma_x;
    row.gamma_u = c.gamma_u;
    row.p = c.p;
    row.target_value = opt.target_per_k[i];
    out.search.per_k.push_back(row);
  }
  return out;
}

}  // namespace boundcheck::bounds
