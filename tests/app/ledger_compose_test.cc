// The composition of the slack ledger (app/report/ledger.h) without simulation (the S
// substitutes and user values): the baseline is the paper, the cumulative end state does
// not depend on the order of the steps, the Shapley values sum to the total, the bars of
// the cumulative chain sum to the total, and the link modes do what they say.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "app/report/ledger.h"
#include "bounds/counterfactual.h"
#include "bounds/quantities.h"
#include "lib/errors.h"
#include "lib/plant_file.h"

namespace boundcheck::ledger {
namespace ledger_compose_test {
namespace {

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool SameState(const ChainState& a, const ChainState& b) {
  return a.T0.value == b.T0.value && a.T0_half_delta.value == b.T0_half_delta.value &&
         SameBits(a.epsilon, b.epsilon) && SameBits(a.epsilon_max, b.epsilon_max) &&
         SameBits(a.lambda, b.lambda) && SameBits(a.beta, b.beta) &&
         SameBits(a.log_N3, b.log_N3) && a.tau0_prime.value == b.tau0_prime.value &&
         SameBits(a.tau0_prime_approx, b.tau0_prime_approx) && SameBits(a.log_K, b.log_K) &&
         SameBits(a.bound_at_tau, b.bound_at_tau) && SameBits(a.bound_sup, b.bound_sup) &&
         SameBits(a.bound_limit, b.bound_limit) &&
         SameBits(a.tau_informative, b.tau_informative);
}

struct Fixture {
  Problem problem = LoadPlantFile(std::string(BOUNDCHECK_SOURCE_DIR) +
                                  "/reports/plants/example-certified.toml");
  bounds::Quantities q = [this] {
    bounds::QuantitiesOptions o;
    o.design_queries = false;
    return bounds::ComputeQuantities(problem, o);
  }();
};

const Fixture& TheFixture() {
  static const Fixture f;
  return f;
}

LedgerSettings NoSimulation() {
  LedgerSettings s;
  s.measure_links = false;
  s.chains = {"safe", "oracle"};
  return s;
}

const LedgerResult& SafeLedger() {
  static const LedgerResult r = ComputeLedger(TheFixture().problem, TheFixture().q, NoSimulation());
  return r;
}

TEST_CASE("TheLedgerBaselineIsThePapersChain", "[ledger]") {
  const Fixture& f = TheFixture();
  const LedgerResult& r = SafeLedger();
  CHECK(SameState(r.baseline, EvaluateChain(f.problem, f.q, {}, r.tau_star)));
  CHECK(r.tau_star == static_cast<double>(f.problem.simulation.horizon / f.problem.kappa));
  CHECK(r.rows.size() == Links().size());
  CHECK_FALSE(r.validation_failed);
  CHECK(r.confidence.alpha_total == 0.0);  // S only
}

TEST_CASE("TheCumulativeEndStateDoesNotDependOnTheOrderOfTheSteps", "[ledger]") {
  const Fixture& f = TheFixture();
  const LedgerResult& r = SafeLedger();
  for (const char* name : {"safe", "oracle"}) {
    CAPTURE(name);
    const Chain& chain = r.chains.at(name);
    REQUIRE(chain.links.size() >= 5);
    std::vector<const Substitute*> subs;
    for (LinkId id : chain.links) {
      const LedgerRow& row = r.rows.at(static_cast<std::size_t>(id));
      subs.push_back(&row.substitutes.at(row.used.at(name)));
    }
    ChainOverrides base;
    base.eps_policy = r.settings.eps_policy;
    CHECK(SameState(EvaluateSubstitutes(f.problem, f.q, base, subs, r.tau_star), chain.final_state));
    std::mt19937_64 rng(27);
    for (int k = 0; k < 5; ++k) {
      std::shuffle(subs.begin(), subs.end(), rng);
      CHECK(SameState(EvaluateSubstitutes(f.problem, f.q, base, subs, r.tau_star),
                      chain.final_state));
    }
  }
}

TEST_CASE("TheShapleyValuesAndTheCumulativeBarsSumToTheTotal", "[ledger]") {
  const LedgerResult& r = SafeLedger();
  const ChainState& final_state = r.chains.at("safe").final_state;
  // Efficiency: the branches sum to v(all) - v(none) for every quantity.
  for (const auto& [key, by_branch] : r.shapley.d_log10) {
    CAPTURE(key);
    double sum = 0.0;
    for (const auto& [branch, v] : by_branch) sum += v;
    CHECK(std::abs(sum - r.shapley.total.at(key)) < 1e-12);
  }
  CHECK(std::abs(r.shapley.total.at("tau0_prime") -
                 (std::log10(final_state.tau0_prime_approx) -
                  std::log10(r.baseline.tau0_prime_approx))) < 1e-12);
  // The headline chain here is "safe" (no calibrated chain asked): its bars.
  double bars = 0.0;
  for (const LedgerRow& row : r.rows) {
    if (row.cumulative) bars += row.cumulative->d_log10.tau0_prime_approx;
  }
  CHECK(std::abs(bars - r.shapley.total.at("tau0_prime")) < 1e-9);
  // Assembly moves neither T_0 nor tau_0' (design §3.3).
  CHECK(r.shapley.d_log10.at("tau0_prime").at("assembly") == 0.0);
  CHECK(r.shapley.d_log10.at("T0").at("assembly") == 0.0);
  // The sound chain moves tau_0' down; the bound at tau* falls most through assembly.
  CHECK(r.shapley.total.at("tau0_prime") < -1.0);
  CHECK(r.shapley.d_log10.at("bound_at_tau").at("assembly") < -5.0);
}

TEST_CASE("EachCumulativeStepOfTheSafeChainIsNonIncreasing", "[ledger]") {
  const LedgerResult& r = SafeLedger();
  const Chain& chain = r.chains.at("safe");
  ChainState previous = r.baseline;
  for (std::size_t i = 0; i < chain.steps.size(); ++i) {
    CAPTURE(ToString(chain.links[i]));
    const ChainState& s = chain.steps[i];
    CHECK(s.tau0_prime_approx <= previous.tau0_prime_approx);
    CHECK(s.log_K <= previous.log_K);
    CHECK(s.bound_at_tau <= previous.bound_at_tau);
    CHECK(s.tau_informative <= previous.tau_informative);
    // T_0 only rises where the BMSB re-selection trades it for tau_0' (design §3.3).
    if (chain.links[i] != LinkId::kBmsb) CHECK(s.T0.approx <= previous.T0.approx);
    previous = s;
  }
}

TEST_CASE("TheEpsPoliciesFixedAndMinSupDoWhatTheySay", "[ledger][theorem:stability-bound-all-epsilon]") {
  const Fixture& f = TheFixture();
  const std::optional<Substitute> drift = NominalDriftClosedForm(f.problem, f.q);
  REQUIRE(drift);
  const double tau = static_cast<double>(f.problem.simulation.horizon / f.problem.kappa);
  ChainOverrides fraction, fixed, min_sup;
  drift->apply(fraction);
  drift->apply(fixed);
  drift->apply(min_sup);
  fixed.eps_policy = EpsPolicy::kFixed;
  min_sup.eps_policy = EpsPolicy::kMinSup;
  const ChainState a = EvaluateChain(f.problem, f.q, fraction, tau);
  const ChainState b = EvaluateChain(f.problem, f.q, fixed, tau);
  const ChainState c = EvaluateChain(f.problem, f.q, min_sup, tau);
  CHECK(b.epsilon == *f.q.epsilon);  // the plant's eps
  CHECK(a.epsilon > b.epsilon);      // the same fraction of a larger epsilon_max
  CHECK(a.epsilon / a.epsilon_max == Approx(*f.q.epsilon / *f.q.epsilon_max).epsilon(1e-15));
  CHECK(c.bound_sup <= a.bound_sup * (1 + 1e-9));  // the minimiser of the sup
  CHECK(c.bound_sup <= b.bound_sup * (1 + 1e-9));
}

TEST_CASE("ACalibratedSubstituteThatFailsItsValidationIsRefusedAndFlagged", "[ledger]") {
  const Fixture& f = TheFixture();
  auto envelope = [](const char* verdict, double scale) {
    Substitute s;
    s.link = LinkId::kEstimEnvelope;
    s.cls = SubstituteClass::kCalibrated;
    s.value = scale;
    s.method = "test envelope";
    s.level = 0.025;
    s.validation = Validation{2000, std::string(verdict) == "FAIL" ? 400 : 10, 0.0, 0.0, verdict};
    s.validated = std::string(verdict) == "PASS";
    s.apply = [scale](ChainOverrides& o) {
      o.envelope_scale = scale;
      o.burn_in = 1000;
    };
    return s;
  };
  LedgerSettings s = NoSimulation();
  s.chains = {"safe", "calibrated"};
  s.given = {envelope("FAIL", 1e7)};  // an inflated calibration that failed
  const LedgerResult failed = ComputeLedger(f.problem, f.q, s);
  CHECK(failed.validation_failed);
  const Chain& calibrated = failed.chains.at("calibrated");
  CHECK(std::count(calibrated.links.begin(), calibrated.links.end(), LinkId::kEstimEnvelope) == 0);
  CHECK(std::any_of(failed.notes.begin(), failed.notes.end(), [](const std::string& n) {
    return n.find("FAILED its fresh-trial validation") != std::string::npos;
  }));
  // The same substitute validated is used, in the calibrated chain only, with its alpha.
  s.given = {envelope("PASS", 1e5)};
  const LedgerResult passed = ComputeLedger(f.problem, f.q, s);
  CHECK_FALSE(passed.validation_failed);
  const Chain& c = passed.chains.at("calibrated");
  CHECK(std::count(c.links.begin(), c.links.end(), LinkId::kEstimEnvelope) == 1);
  const Chain& safe = passed.chains.at("safe");
  CHECK(std::count(safe.links.begin(), safe.links.end(), LinkId::kEstimEnvelope) == 0);
  CHECK(c.final_state.tau0_prime_approx < safe.final_state.tau0_prime_approx);
  CHECK(passed.confidence.alpha_total == Approx(s.alpha / 2.0));
}

TEST_CASE("LinkModesOffPaperAndValueDoWhatTheySay", "[ledger]") {
  const Fixture& f = TheFixture();
  LedgerSettings s = NoSimulation();
  s.orders = {"one", "proof"};
  s.links[LinkId::kNominalDrift] = {LinkMode::kOff, 0.0};
  s.links[LinkId::kFoldK] = {LinkMode::kPaper, 0.0};
  s.links[LinkId::kNoiseJoint] = {LinkMode::kValue, 0.25};
  const LedgerResult r = ComputeLedger(f.problem, f.q, s);
  for (const auto& [name, chain] : r.chains) {
    CAPTURE(name);
    for (LinkId id : {LinkId::kNominalDrift, LinkId::kFoldK, LinkId::kNoiseJoint}) {
      CHECK(std::count(chain.links.begin(), chain.links.end(), id) == 0);
    }
  }
  const LedgerRow& noise = r.rows.at(static_cast<std::size_t>(LinkId::kNoiseJoint));
  REQUIRE(noise.one_at_a_time);
  CHECK(noise.substitutes.back().cls == SubstituteClass::kUser);
  CHECK(std::any_of(r.notes.begin(), r.notes.end(), [](const std::string& n) {
    return n.find("noise-joint is user-given (class U") != std::string::npos;
  }));
  CHECK(r.shapley.d_log10.empty());  // not asked
  // A value a link does not take, and an unknown chain, are bad input (exit 2).
  LedgerSettings bad = NoSimulation();
  bad.links[LinkId::kMarkov] = {LinkMode::kValue, 1.0};
  CHECK_THROWS_AS(ComputeLedger(f.problem, f.q, bad), InputError);
  LedgerSettings bad_chain = NoSimulation();
  bad_chain.chains = {"safe", "magic"};
  CHECK_THROWS_AS(ComputeLedger(f.problem, f.q, bad_chain), InputError);
}

}  // namespace
}  // namespace ledger_compose_test
}  // namespace boundcheck::ledger
