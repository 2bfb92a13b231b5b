// The counterfactual chain of the slack ledger (bounds/counterfactual.h): the identity with
// the paper (every committed plant, bit for bit), the per-link explicit paper values, the
// monotonicity of the chain in each substitute, the static factor table and the sound
// substitutes.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "bounds/counterfactual.h"
#include "bounds/drift.h"
#include "bounds/quantities.h"
#include "bounds/quantities_io.h"
#include "bounds/stability.h"
#include "lib/errors.h"
#include "lib/plant_file.h"

namespace boundcheck::ledger {
namespace counterfactual_test {
namespace {

std::string PlantPath(const std::string& name) {
  return std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/" + name + ".toml";
}

bounds::Quantities QuantitiesOf(const Problem& problem) {
  bounds::QuantitiesOptions options;
  options.design_queries = false;
  return bounds::ComputeQuantities(problem, options);
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool SameCount(const ExactCount& a, const ExactCount& b) {
  return a.fits_uint64 == b.fits_uint64 && a.value == b.value && SameBits(a.approx, b.approx);
}

bool SameState(const ChainState& a, const ChainState& b) {
  return SameCount(a.T0, b.T0) && SameCount(a.T0_half_delta, b.T0_half_delta) &&
         SameBits(a.epsilon, b.epsilon) && SameBits(a.epsilon_max, b.epsilon_max) &&
         SameBits(a.lambda, b.lambda) && SameBits(a.beta, b.beta) &&
         SameBits(a.log_N3, b.log_N3) && SameCount(a.tau0_prime, b.tau0_prime) &&
         SameBits(a.tau0_prime_approx, b.tau0_prime_approx) && SameBits(a.log_K, b.log_K) &&
         SameBits(a.bound_at_tau, b.bound_at_tau) && SameBits(a.bound_sup, b.bound_sup) &&
         SameBits(a.bound_limit, b.bound_limit) &&
         SameBits(a.tau_informative, b.tau_informative);
}

double TauStar(const Problem& p) {
  return static_cast<double>(p.simulation.horizon / p.kappa);
}

// The committed plants on which theorem:stability-bound-all-epsilon is evaluated.
std::vector<std::string> TheoremPlants() {
  std::vector<std::string> out;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants")) {
    if (entry.path().extension() == ".toml") out.push_back(entry.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST_CASE("EveryLinkAtPaperEqualsTheBoundsQuantitiesBitForBitOnEveryCommittedPlant",
          "[ledger][theorem:stability-bound-all-epsilon]") {
  int evaluated = 0;
  for (const std::string& name : TheoremPlants()) {
    CAPTURE(name);
    const Problem problem = LoadPlantFile(PlantPath(name));
    const bounds::Quantities q = QuantitiesOf(problem);
    if (!q.log_K || !q.T0) continue;  // the theorem is not evaluated on this plant
    ++evaluated;
    const ChainState s = EvaluateChain(problem, q, {}, TauStar(problem));
    CHECK(s.T0.fits_uint64);
    CHECK(s.T0.value == *q.T0);
    CHECK(s.T0_half_delta.value == *q.T0_half_delta);
    CHECK(SameBits(s.epsilon, *q.epsilon));
    CHECK(SameBits(s.epsilon_max, *q.epsilon_max));
    CHECK(SameBits(s.lambda, *q.lambda));
    CHECK(SameBits(s.beta, *q.beta));
    CHECK(SameBits(s.log_N3, *q.log_N3));
    CHECK(SameBits(s.tau0_prime_approx, *q.tau0_prime_approx));
    if (q.tau0_prime) CHECK(s.tau0_prime.value == *q.tau0_prime);
    CHECK(SameBits(s.log_K, *q.log_K));
    CHECK(SameBits(s.bound_sup, *q.bound_sup));
    CHECK(SameBits(s.bound_limit, *q.bound_limit));
    // B(tau*) as bounds/quantities.h's TheoremBoundAt evaluates it (up to its ln(2/delta),
    // which it forms as log(2/delta) instead of through FailureProbability).
    CHECK(s.bound_at_tau == Approx(*bounds::TheoremBoundAt(q, problem.delta, TauStar(problem)))
                                .epsilon(1e-15));

    // The same numbers as `bounds --json` writes them (bounds/quantities_io.h ToJson).
    const nlohmann::json j = bounds::ToJson(q, problem)["quantities"];
    CHECK(j["T0"].get<std::uint64_t>() == s.T0.value);
    CHECK(j["T0_half_delta"].get<std::uint64_t>() == s.T0_half_delta.value);
    for (const auto& [key, value] :
         std::vector<std::pair<const char*, double>>{{"epsilon", s.epsilon},
                                                     {"epsilon_max", s.epsilon_max},
                                                     {"lambda", s.lambda},
                                                     {"beta", s.beta},
                                                     {"log_N3", s.log_N3},
                                                     {"tau0_prime_approx", s.tau0_prime_approx},
                                                     {"log_K", s.log_K},
                                                     {"bound_sup", s.bound_sup},
                                                     {"bound_limit", s.bound_limit}}) {
      CAPTURE(key);
      CHECK(SameBits(j[key].get<double>(), value));
    }
    if (q.tau0_prime) CHECK(j["tau0_prime"].get<std::uint64_t>() == s.tau0_prime.value);

    // Per link: forcing each link's explicit paper value reproduces the baseline bit for bit.
    for (const LinkInfo& link : Links()) {
      CAPTURE(ToString(link.id));
      ChainOverrides o;
      ApplyPaperValue(link.id, problem, q, o);
      CHECK(SameState(EvaluateChain(problem, q, o, TauStar(problem)), s));
    }
    // All at once too.
    ChainOverrides all;
    for (const LinkInfo& link : Links()) ApplyPaperValue(link.id, problem, q, all);
    CHECK(SameState(EvaluateChain(problem, q, all, TauStar(problem)), s));
  }
  CHECK(evaluated >= 2);
}

struct Example {
  Problem problem = LoadPlantFile(PlantPath("example-certified"));
  bounds::Quantities q = QuantitiesOf(problem);
  ChainState base = EvaluateChain(problem, q, {}, TauStar(problem));
};

const Example& TheExample() {
  static const Example e;
  return e;
}

// Every quantity of the ledger no larger than in `b` (the substitute helps or is neutral).
void CheckNotWorse(const ChainState& s, const ChainState& b) {
  CHECK(s.T0_half_delta.approx <= b.T0_half_delta.approx);
  CHECK(s.tau0_prime_approx <= b.tau0_prime_approx);
  CHECK(s.log_K <= b.log_K);
  CHECK(s.bound_at_tau <= b.bound_at_tau);
  CHECK(s.bound_sup <= b.bound_sup);
  CHECK(s.tau_informative <= b.tau_informative);
}

TEST_CASE("AnySubstituteBetweenTheSharperValueAndThePapersMakesNothingWorse",
          "[ledger][theorem:stability-bound-all-epsilon]") {
  const Example& e = TheExample();
  const double tau = TauStar(e.problem);
  const bounds::DriftInputs drift = ChainDriftInputs(e.problem, e.q, {});
  const double paper_drift = drift.D / drift.norm_R_pinv;
  const std::optional<Substitute> nominal = NominalDriftClosedForm(e.problem, e.q);
  REQUIRE(nominal);
  const double sharp_drift = -nominal->value;
  REQUIRE(sharp_drift > paper_drift);
  std::mt19937_64 rng(27);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 6; ++i) {
    const double w = u(rng);
    CAPTURE(w);
    ChainOverrides o;
    // nominal drift between the paper's and the closed form's
    o.nominal_drift = paper_drift + w * (sharp_drift - paper_drift);
    CheckNotWorse(EvaluateChain(e.problem, e.q, o, tau), e.base);
    // the envelope scale in [1, 1e6]
    ChainOverrides s;
    s.envelope_scale = std::pow(10.0, 6.0 * w);
    CheckNotWorse(EvaluateChain(e.problem, e.q, s, tau), e.base);
    // the control-error slope between M_q/100 and M_q
    ChainOverrides c;
    c.ce_error = bounds::ControlErrorCurve{drift.M_q * std::pow(10.0, -2.0 * w), drift.m_q, {}, {}};
    CheckNotWorse(EvaluateChain(e.problem, e.q, c, tau), e.base);
    // the joint noise exponent between 0 and M_Vbar + M_Wbar
    ChainOverrides n;
    n.noise_exponent = w * (e.q.M_Vbar + e.q.M_Wbar);
    CheckNotWorse(EvaluateChain(e.problem, e.q, n, tau), e.base);
  }
  // tau_0' is non-increasing in S-hat and in the margin, non-decreasing in the CE slope.
  double last = e.base.tau0_prime_approx;
  for (double scale : {2.0, 10.0, 1e3, 1e5}) {
    ChainOverrides o;
    o.envelope_scale = scale;
    const double t = EvaluateChain(e.problem, e.q, o, tau).tau0_prime_approx;
    CHECK(t <= last);
    last = t;
  }
  last = 0.0;
  for (double f : {0.01, 0.1, 0.5, 1.0}) {
    ChainOverrides o;
    o.ce_error = bounds::ControlErrorCurve{drift.M_q * f, drift.m_q, {}, {}};
    const double t = EvaluateChain(e.problem, e.q, o, tau).tau0_prime_approx;
    CHECK(t >= last);
    last = t;
  }
  // Each sound substitute on its own makes nothing worse.
  for (const Substitute& sub : SoundSubstitutes(e.problem, e.q)) {
    CAPTURE(ToString(sub.link), sub.method);
    ChainOverrides o;
    sub.apply(o);
    const ChainState s = EvaluateChain(e.problem, e.q, o, tau);
    if (sub.link == LinkId::kBmsb) {
      // re-selected for tau_0': T_0 may grow (design §3.3), the rest does not
      CHECK(s.tau0_prime_approx <= e.base.tau0_prime_approx);
      CHECK(s.log_K <= e.base.log_K);
      continue;
    }
    CheckNotWorse(s, e.base);
  }
}

TEST_CASE("AnEnvelopeScaleIsTheExactCountAtAScaledEpsilon", "[ledger][def:tau_0']") {
  const Example& e = TheExample();
  ChainOverrides o;
  o.envelope_scale = 1000.0;
  o.burn_in = 1000;
  const ChainState s = EvaluateChain(e.problem, e.q, o, TauStar(e.problem));
  const bounds::EstimationInputs est = ChainEstimationInputs(e.problem, e.q, {});
  const ExactCount direct = bounds::AccuracyBlocksCount(
      1000.0 * s.epsilon, bounds::FailureProbability::FromDelta(e.problem.delta).Halved(),
      e.problem.kappa, est);
  CHECK(s.T0_half_delta.value == 1000);
  CHECK(s.tau0_prime.value == std::max<std::uint64_t>(direct.value, 1000 / e.problem.kappa));
}

TEST_CASE("TheMinOfCasesAndTheInformativeTimeFollowTheirDefinitions",
          "[ledger][theorem:stability-bound-all-epsilon]") {
  const Example& e = TheExample();
  const double tau = TauStar(e.problem);
  ChainOverrides o;
  o.assembly = Assembly::kMinOfCases;
  const ChainState s = EvaluateChain(e.problem, e.q, o, tau);
  // Case 2 at tau* = 5000 is ln(2/delta) + |x0| + G tau, far below ln K there.
  const bounds::DriftInputs drift = ChainDriftInputs(e.problem, e.q, {});
  const double log2d = bounds::FailureProbability::FromDelta(e.problem.delta).Halved().LogInvDelta();
  CHECK(s.bound_at_tau ==
        bounds::LogWorstCaseGrowthBound(tau, log2d, drift, e.problem.x0.norm()));
  CHECK(s.bound_at_tau < 1e-10 * e.base.bound_at_tau);
  CHECK(s.tau0_prime_approx == e.base.tau0_prime_approx);
  CHECK(s.log_K == e.base.log_K);
  CHECK(s.bound_sup <= e.base.bound_sup);
  // tau_informative: B(t) <= limit + 1 from there on, and not just before.
  const ChainState b = e.base;
  const bounds::StabilityBoundParts parts = bounds::TheoremBoundParts(
      b.epsilon, bounds::FailureProbability::FromDelta(e.problem.delta), e.problem.kappa, drift,
      ChainEstimationInputs(e.problem, e.q, {}));
  CHECK(parts.At(b.tau_informative * (1 + 1e-9)) <= b.bound_limit + 1.0);
  CHECK(parts.At(b.tau_informative * (1 - 1e-6)) > b.bound_limit + 1.0);
  // Geometric growth (||A|| < 1) with the min of cases: the tau-uniform bound.
  ChainOverrides g = o;
  g.growth.form = GrowthForm::kGeometric;
  const ChainState sg = EvaluateChain(e.problem, e.q, g, tau);
  CHECK(sg.log_K < b.log_K);
  CHECK(sg.bound_at_tau < 20.0);
}

TEST_CASE("TheStaticFactorsSumToLog10Tau0PrimeAndCerrMovesItByTwoOrders",
          "[ledger][def:e][def:tau_0']") {
  const Example& e = TheExample();
  const StaticFactors f = StaticFactorsOf(e.problem, e.q);
  REQUIRE_FALSE(f.T0_binds);
  const auto& t = f.terms;
  const double sum =
      t.c_err2 + t.sigma2 + t.p_inv2 + t.lambda_min_inv + t.eps_inv2 + t.L + t.kappa_inv;
  CHECK(std::abs(sum - f.log10_tau0_prime) < 1e-12);
  const auto& l = f.L_parts;
  CHECK(std::abs(l.union_T + l.moment_growth + l.log_det_Gamma_inv + l.covering + l.delta - f.L) <
        1e-12 * f.L);
  // log10 tau_0' itself, up to its ceiling
  CHECK(std::abs(f.log10_tau0_prime - std::log10(e.base.tau0_prime_approx)) < 1e-12);
  // c_err -> c_err/10: -2 orders from c_err^2, plus the logarithmic feedback of L(t_eps):
  // t_eps falls 100-fold, so 2(N+1) ln(t+1) + N ln f2 falls by ~ (4N+2) ln 10^2 ~ 64 of
  // L ~ 779 here, log10 0.92 ~ -0.037 (the design's estimate, -2.00 +- 0.02, took the
  // feedback as 1 %). The static table accounts for it exactly.
  ChainOverrides o;
  o.estim_constants = bounds::EstimConstants{e.problem.estim_profile.c_err / 10.0,
                                             e.problem.estim_profile.c_T,
                                             e.problem.estim_profile.c_p};
  const ChainState s = EvaluateChain(e.problem, e.q, o, TauStar(e.problem));
  const double d = std::log10(s.tau0_prime_approx) - std::log10(e.base.tau0_prime_approx);
  const StaticFactors g = StaticFactorsOf(e.problem, e.q, o);
  REQUIRE_FALSE(g.T0_binds);
  CHECK(std::abs(g.terms.c_err2 - (f.terms.c_err2 - 2.0)) < 1e-12);
  CHECK(std::abs(d - (-2.0 + g.terms.L - f.terms.L)) < 1e-12);
  CHECK(g.terms.L - f.terms.L < 0.0);
  CHECK(std::abs(d + 2.0) < 0.05);
}

TEST_CASE("TheSoundSubstitutesSayWhatTheyRestOn", "[ledger]") {
  const Example& e = TheExample();
  const std::vector<Substitute> subs = SoundSubstitutes(e.problem, e.q);
  std::vector<LinkId> links;
  for (const Substitute& s : subs) {
    CAPTURE(ToString(s.link));
    links.push_back(s.link);
    CHECK(s.cls == SubstituteClass::kSound);
    CHECK_FALSE(s.method.empty());
    CHECK_FALSE(s.assumption.empty());
    CHECK(s.apply);
  }
  // example-certified: ||A|| < 1, a certified BMSB, Algorithm 1's closed forms.
  for (LinkId id : {LinkId::kBmsb, LinkId::kGramUpper, LinkId::kNominalDrift, LinkId::kEpsUniform,
                    LinkId::kGrowth, LinkId::kFoldK, LinkId::kBoundTime}) {
    CHECK(std::count(links.begin(), links.end(), id) == 1);
  }
  const auto growth = std::find_if(subs.begin(), subs.end(),
                                   [](const Substitute& s) { return s.link == LinkId::kGrowth; });
  CHECK(growth->method.find("owes nothing to learning") != std::string::npos);
  // -D/||g|| is sharper than -D/||R_*^dagger|| and no sharper than the search (design §2.2).
  const auto nominal = std::find_if(subs.begin(), subs.end(), [](const Substitute& s) {
    return s.link == LinkId::kNominalDrift;
  });
  CHECK(nominal->value <= PaperValue(LinkId::kNominalDrift, e.problem, e.q));
}

TEST_CASE("LinkIdsRoundTripAndUnknownOnesAreRefused", "[ledger]") {
  for (const LinkInfo& link : Links()) {
    CHECK(LinkIdFromString(ToString(link.id)) == link.id);
    CHECK_FALSE(link.labels.empty());
  }
  CHECK_FALSE(LinkIdFromString("Bmsb"));
  CHECK(std::string(ToString(LinkId::kUnionT)) == "union-T");
  const Example& e = TheExample();
  ChainOverrides o;
  CHECK_THROWS_AS(ApplyUserValue(LinkId::kMarkov, 1.0, e.problem, e.q, o), InputError);
  CHECK_THROWS_AS(ApplyUserValue(LinkId::kNominalDrift, 0.5, e.problem, e.q, o), InputError);
  CHECK_THROWS_AS(ApplyUserValue(LinkId::kBmsb, 1.5, e.problem, e.q, o), InputError);
  // A curve that is not monotone is refused with the offending point.
  bounds::ControlErrorCurve bad{0.0, 0.0, {0.0, 1e-4, 2e-4}, {0.0, 1e-2, 5e-3}};
  CHECK_THROWS_WITH(bad.Domain(), Catch::Contains("delta[2]"));
}

}  // namespace
}  // namespace counterfactual_test
}  // namespace boundcheck::ledger
