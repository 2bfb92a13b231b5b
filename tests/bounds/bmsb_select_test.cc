// The BMSB certificate wired into the product: [bmsb] certify = true chooses
// (k, Gamma_sb, p) by bounds/bmsb_select.h and every downstream quantity uses them.
#include <cmath>
#include <optional>
#include <string>

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include "bounds/bmsb.h"
#include "bounds/bmsb_select.h"
#include "bounds/quantities.h"
#include "lib/errors.h"
#include "lib/plant_file.h"

#include "tests/test_support.h"

namespace boundcheck::bounds {
namespace bmsb_select_test {
namespace {

using testing::CommittedPlant;

// The text of a committed plant file with one exact substring replaced.
std::string Edited(const std::string& file, const std::string& from, const std::string& to) {
  return testing::Replaced(testing::Slurp(CommittedPlant(file)), from, to);
}

Problem Parse(const std::string& text, const std::string& name) {
  return ParsePlantToml(text, name + ".toml");
}

// The BMSB table of a committed plant file replaced by `table`.
std::string WithBmsb(const std::string& file, const std::string& table) {
  std::string text = testing::Slurp(CommittedPlant(file));
  const auto from = text.find("\n[bmsb]\n");
  const auto to = text.find("\n[bound]\n");
  REQUIRE(from != std::string::npos);
  REQUIRE(to != std::string::npos);
  return text.replace(from + 1, to - from, "[bmsb]\n" + table + "\n");
}

// A committed plant file that certifies its own BMSB constants: its [bmsb] table
// is `certify = true` and KEYS (the target and its tau), parsed as NAME.toml.
Problem CertifyingPlant(const std::string& file, const std::string& keys, const std::string& name) {
  return Parse(WithBmsb(file, "certify = true\n" + keys), name);
}

// The quantities of PROBLEM, whose BMSB constants the selection chose.
Quantities SelectedQuantities(const Problem& problem) {
  Quantities q = ComputeQuantities(problem);
  REQUIRE(q.bmsb_selection.has_value());
  return q;
}

// The selection minimised TARGET, and its value is DOWNSTREAM, the quantity the
// rest of the product reads, to the bit.
void CheckSelectedTargetIs(const Quantities& q, BmsbTarget target,
                           const std::optional<double>& downstream) {
  CHECK(q.bmsb_selection->target == target);
  REQUIRE(downstream.has_value());
  CHECK(q.bmsb_selection->target_value == *downstream);
}

const AssumptionStatus& Assumption(const Quantities& q, const std::string& id) {
  for (const auto& a : q.assumptions) {
    if (a.id == id) return a;
  }
  FAIL("no assumption " << id);
  return q.assumptions.front();
}

BmsbTargetContext ContextOf(const Problem& problem, const Quantities& q) {
  BmsbTargetContext ctx;
  ctx.base = q.bmsb_selection->estimation;
  ctx.delta = problem.delta;
  ctx.kappa = problem.kappa;
  return ctx;
}

TEST_CASE("CertifiedPlantUsesTheCertificateAtTheChosenConstants", "[assump:bmsb]") {
  const Problem problem = LoadPlantFile(CommittedPlant("example-certified.toml"));
  const Quantities q = ComputeQuantities(problem);
  REQUIRE(q.bmsb_source == BmsbSource::kCertified);
  REQUIRE(q.bmsb_selection.has_value());
  const BmsbSelection& sel = *q.bmsb_selection;
  const BmsbCertificate& c = sel.certificate;
  CHECK(sel.target == BmsbTarget::kT0);
  CHECK(sel.fallback_note.empty());

  // The product's p is the certificate's p at the chosen (k, gamma), recomputed alone.
  const BmsbCertificate again = CertifyBmsbForProblem(problem, c.k, c.gamma_x, c.gamma_u);
  CHECK(again.p == *q.bmsb_p);
  CHECK(*q.bmsb_k == c.k);
  CHECK(c.k >= 2);
  CHECK(c.p > 0.0);
  CHECK(c.p <= c.p_upper);
  CHECK(c.p <= (c.k - 1.0) / (2.0 * c.k));  // the gamma -> 0 limit of p* (default form)
  Eigen::VectorXd diag(3);
  diag << c.gamma_x * c.gamma_x, c.gamma_x * c.gamma_x, c.gamma_u * c.gamma_u;
  CHECK(*q.Gamma_sb == Eigen::MatrixXd(diag.asDiagonal()));

  // The downstream T_0 is the minimised target, and it is built from the same inputs.
  REQUIRE(q.T0.has_value());
  CHECK(static_cast<double>(*q.T0) == sel.target_value);
  CHECK(sel.estimation.p == c.p);
  CHECK(sel.estimation.Gamma_sb == *q.Gamma_sb);
  REQUIRE(q.tau0_prime_approx.has_value());

  const AssumptionStatus& a = Assumption(q, "assump:bmsb");
  CHECK(a.holds);
  CHECK(a.detail.rfind(fmt::format("certified (k = {}, gamma_x = ", c.k), 0) == 0);
  CHECK(q.TheoremApplies());
}

TEST_CASE("SelectionImprovesTheTargetOverFixedChoices", "[assump:bmsb]") {
  const Problem problem = LoadPlantFile(CommittedPlant("example-certified.toml"));
  const Quantities q = SelectedQuantities(problem);
  const BmsbTargetContext ctx = ContextOf(problem, q);
  const double chosen = q.bmsb_selection->target_value;
  // Fixed choices: the design note's example, small gammas, and the hand-given
  // example.toml constants' Gamma_sb = 0.01 I (gamma = 0.1).
  struct Fixed {
    int k;
    double gamma_x, gamma_u;
  };
  for (const Fixed f : {Fixed{2, 0.1, 0.1}, Fixed{2, 0.01, 0.01}, Fixed{3, 0.01, 0.01},
                        Fixed{4, 0.02, 0.1}, Fixed{3, 0.001, 0.2}}) {
    INFO("k = " << f.k << ", gamma = (" << f.gamma_x << ", " << f.gamma_u << ")");
    const BmsbCertificate c = CertifyBmsbForProblem(problem, f.k, f.gamma_x, f.gamma_u);
    const double value = BmsbTargetValue(c, ctx, BmsbTarget::kT0);
    CHECK(chosen <= value);
  }
  // The value is T_0 itself: recomputing at the chosen constants gives it back.
  CHECK(BmsbTargetValue(q.bmsb_selection->certificate, ctx, BmsbTarget::kT0) == chosen);
}

TEST_CASE("TargetValueIsInfiniteWhereTheCertificateGivesNothing", "[assump:bmsb]") {
  const Problem problem = LoadPlantFile(CommittedPlant("example.toml"));
  BmsbTargetContext ctx;
  ctx.base.n = 2;
  ctx.base.m = 1;
  ctx.base.sigma2 = 0.01;
  ctx.base.tr_Sigma_V = 0.04;
  ctx.base.tr_Sigma_W = 0.02;
  ctx.base.norm_B = 0.5;
  ctx.base.D = problem.D();
  ctx.base.norm_x0 = std::sqrt(2.0);
  ctx.kappa = 2;
  // gamma_u >= C: p = 0, so T_0 is undefined: +inf, not an exception.
  const BmsbCertificate zero = CertifyBmsbForProblem(problem, 2, 0.01, 0.5);
  REQUIRE(zero.p == 0.0);
  CHECK(BmsbTargetValue(zero, ctx, BmsbTarget::kT0) == std::numeric_limits<double>::infinity());
  // Targets that need eps refuse a context without it.
  const BmsbCertificate good = CertifyBmsbForProblem(problem, 2, 0.01, 0.01);
  CHECK_THROWS_AS(BmsbTargetValue(good, ctx, BmsbTarget::kTau0Prime), InputError);
  CHECK(BmsbTargetFromString("bound") == BmsbTarget::kBound);
  CHECK_THROWS_WITH(BmsbTargetFromString("T_0"),
                    "BmsbTargetFromString: the target is \"T_0\", but must be one of \"T0\", "
                    "\"tau0_prime\", \"bound\" (assump:bmsb)");
}

TEST_CASE("Tau0PrimeTargetIsTheDownstreamValue", "[assump:bmsb]") {
  const Quantities q =
      SelectedQuantities(CertifyingPlant("example.toml", "target = \"tau0_prime\"\n", "tau0"));
  CheckSelectedTargetIs(q, BmsbTarget::kTau0Prime, q.tau0_prime_approx);
  CHECK(*q.bmsb_selection->epsilon == *q.epsilon);
}

TEST_CASE("BoundTargetAtTauZeroIsTheDownstreamSupremum", "[assump:bmsb]") {
  const Quantities q =
      SelectedQuantities(CertifyingPlant("example.toml", "target = \"bound\"\n", "bound"));
  CheckSelectedTargetIs(q, BmsbTarget::kBound, q.bound_sup);  // tau = 0: the supremum
}

TEST_CASE("BoundTargetIsTakenAtTheRequestedTau", "[assump:bmsb]") {
  // Where K lambda^tau and N3 are of similar size (ln K ~ 4e18, ln lambda ~ -0.1).
  constexpr double kTau = 1e19;
  // The selection evaluates the bound from StabilityBoundParts, TheoremBoundAt from
  // the rounded ln lambda of Quantities: equal up to a few ulp of tau ln lambda.
  constexpr double kRoundingTolerance = 1e-12;
  const Problem problem =
      CertifyingPlant("example.toml", "target = \"bound\"\ntarget_tau = 1e19\n", "bound-tau");
  const Quantities q = SelectedQuantities(problem);
  CHECK(q.bmsb_selection->target_tau == kTau);
  const auto at = TheoremBoundAt(q, problem.delta, kTau);
  REQUIRE(at.has_value());
  CHECK(q.bmsb_selection->target_value == Approx(*at).epsilon(kRoundingTolerance));
  CHECK(*at < *q.bound_sup);  // the bound decreases in tau
}

TEST_CASE("TargetsNeedingEpsilonFallBackToT0WhenAssumption4Fails", "[assump:bmsb]") {
  const Quantities q =
      SelectedQuantities(CertifyingPlant("paper-plant-1.toml", "target = \"tau0_prime\"\n", "p1"));
  CHECK(q.bmsb_selection->requested == BmsbTarget::kTau0Prime);
  CHECK(q.bmsb_selection->target == BmsbTarget::kT0);
  CHECK_FALSE(q.bmsb_selection->fallback_note.empty());
  CHECK_FALSE(q.epsilon.has_value());
  REQUIRE(q.T0.has_value());
  CHECK(static_cast<double>(*q.T0) == q.bmsb_selection->target_value);
  CHECK(Assumption(q, "assump:bmsb").holds);
  CHECK_FALSE(Assumption(q, "assump:large-sat-level").holds);
}

TEST_CASE("CertifyWinsOverConstantsGivenInTheSameTable", "[assump:bmsb]") {
  const Problem problem = Parse(
      WithBmsb("example.toml", "certify = true\nk = 2\ngamma_sb = 0.01\np = 0.05\n"), "both");
  REQUIRE(problem.bmsb.given());
  const Quantities q = ComputeQuantities(problem);
  CHECK(q.bmsb_source == BmsbSource::kCertified);
  CHECK(*q.bmsb_p != 0.05);
  bool noted = false;
  for (const auto& note : q.notes) noted = noted || note.find("are ignored") != std::string::npos;
  CHECK(noted);
}

TEST_CASE("RefusesToCertifyAStudentTPlant", "[assump:bmsb]") {
  const Problem problem =
      Parse(Edited("example-certified.toml", "law = \"gaussian\"", "law = \"student-t\"\ndof = 5"),
            "t");
  CHECK_THROWS_WITH(
      ComputeQuantities(problem),
      "CertifyBmsb: the disturbance law is student-t, but must be gaussian (the certificate uses "
      "W symmetric and unimodal along every direction, assump:bmsb); give k, Gamma_sb and p by "
      "hand in [bmsb] instead");
  // Given by hand, the same plant is accepted (its other assumptions are its own business).
  const Problem given = Parse(
      Edited("example.toml", "law = \"gaussian\"", "law = \"student-t\"\ndof = 5"), "t-given");
  CHECK(ComputeQuantities(given).bmsb_source == BmsbSource::kGiven);
}


TEST_CASE("TheInformativeCornerReachesTau0PrimeAtT0OnlyWithThePropagatedDirections",
          "[assump:bmsb]") {
  // reports/plants/informative-corner.toml (docs/bmsb-certificate.md section 13): with the
  // propagated directions tau_0' is T_0(delta/2), about 6e4 blocks; with the noise
  // directions the estimation term sets it, beyond 1e12 (gamma_x tied to sigma_W).
  const Problem corner = LoadPlantFile(CommittedPlant("informative-corner.toml"));
  REQUIRE(corner.bmsb.directions == BmsbDirections::kPropagated);
  const Quantities q = ComputeQuantities(corner);
  REQUIRE(q.bmsb_selection.has_value());
  CHECK(q.bmsb_selection->certificate.directions == BmsbDirections::kPropagated);
  CHECK(q.bmsb_selection->certificate.sigma_B == Approx(1.0).epsilon(1e-12));
  REQUIRE(q.tau0_prime.has_value());
  REQUIRE(q.T0_half_delta.has_value());
  CHECK(*q.tau0_prime == *q.T0_half_delta);  // kappa = 1
  CHECK(*q.tau0_prime < 100000);
  CHECK(*q.bmsb_p > 0.2);
  Problem noise = corner;
  noise.bmsb.directions = BmsbDirections::kNoise;
  const Quantities qn = ComputeQuantities(noise);
  REQUIRE(qn.tau0_prime_approx.has_value());
  CHECK(*qn.tau0_prime_approx > 1e12);
}

}  // namespace
}  // namespace bmsb_select_test
}  // namespace boundcheck::bounds
