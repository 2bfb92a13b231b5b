// Hand-given BMSB constants beside the certificate (bounds/quantities.h:
// bmsb_at_given, bmsb_certified, bmsb_certificate_refused) and their JSON.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "bounds/bmsb.h"
#include "bounds/quantities_io.h"
#include "lib/linalg.h"
#include "lib/plant_file.h"

namespace boundcheck::bounds {
namespace quantities_bmsb_test {
namespace {

std::string PlantPath(const std::string& name) {
  return std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/" + name + ".toml";
}

const AssumptionStatus& Bmsb(const Quantities& q) {
  for (const AssumptionStatus& a : q.assumptions) {
    if (a.id == "assump:bmsb") return a;
  }
  FAIL("no assump:bmsb row");
  return q.assumptions.front();
}

TEST_CASE("GivenBmsbConstantsComeWithTheCertificateAtThemAndACertifiedAlternative", "[assump:bmsb]") {
  const Problem problem = LoadPlantFile(PlantPath("example"));
  REQUIRE(problem.bmsb.given());
  REQUIRE_FALSE(problem.bmsb.certify);
  const Quantities q = ComputeQuantities(problem, {.certified_alternative = true});
  CHECK(q.bmsb_source == BmsbSource::kGiven);
  CHECK(ComputeQuantities(problem).bmsb_certified == nullptr);  // only on request
  // The downstream quantities use the given constants.
  CHECK(*q.bmsb_p == *problem.bmsb.p);
  CHECK(*q.T0 == 2150822u);

  // At the given (k = 2, Gamma_sb = 0.01 I): the certificate's own value, which is far
  // below the given p = 0.05 (the + b D term of the later step; docs/bmsb-certificate.md).
  REQUIRE(q.bmsb_at_given.has_value());
  CHECK(q.bmsb_at_given->exact_form);
  const BmsbCertificate direct = CertifyBmsbForProblem(problem, 2, 0.1, 0.1);
  CHECK(q.bmsb_at_given->certificate.p == direct.p);
  CHECK(q.bmsb_at_given->certificate.k == 2);
  CHECK_FALSE(q.bmsb_at_given->covers_given);
  CHECK(Bmsb(q).detail.find("NOT proven") != std::string::npos);

  // The certified alternative is exactly what certify = true gives.
  REQUIRE(q.bmsb_certified != nullptr);
  Problem certified = problem;
  certified.bmsb.certify = true;
  const Quantities c = ComputeQuantities(certified);
  CHECK(q.bmsb_certified->bmsb_source == BmsbSource::kCertified);
  CHECK(*q.bmsb_certified->bmsb_k == *c.bmsb_k);
  CHECK(*q.bmsb_certified->bmsb_p == *c.bmsb_p);
  CHECK(*q.bmsb_certified->T0 == *c.T0);
  CHECK(*q.bmsb_certified->tau0_prime_approx == *c.tau0_prime_approx);
  CHECK(q.bmsb_certified->bmsb_certified == nullptr);  // no recursion
  // Every quantity, not only these: it shares the plant part (noise constants, design
  // queries) with q instead of recomputing it, and must not differ in any bit.
  CHECK(ToJson(*q.bmsb_certified, certified).dump() == ToJson(c, certified).dump());
  CHECK(q.bmsb_certified->notes == c.notes);
  CHECK(q.bmsb_certificate_refused.empty());
  // A plant that certifies has no alternative to itself.
  CHECK_FALSE(c.bmsb_at_given.has_value());
  CHECK(c.bmsb_certified == nullptr);

  const nlohmann::json j = ToJson(q, problem);
  const nlohmann::json& b = j.at("bmsb");
  CHECK(b.at("source") == "given");
  CHECK(b.at("p") == 0.05);
  CHECK(b.at("at_given").at("p").get<double>() == direct.p);
  CHECK(b.at("at_given").at("covers_given") == false);
  const nlohmann::json& alt = b.at("certified_alternative");
  for (const char* key : {"k", "gamma_x", "gamma_u", "p", "target", "target_value", "T0",
                          "T0_half_delta", "tau0_prime", "tau0_prime_approx", "log_K", "Gamma_sb",
                          "search"}) {
    INFO(key);
    CHECK(alt.contains(key));
  }
  CHECK(alt.at("T0").get<std::uint64_t>() == *c.T0);
  CHECK(alt.at("target") == "T0");
  CHECK(alt.at("target_value").get<double>() == static_cast<double>(*c.T0));
  CHECK_FALSE(b.contains("certificate_refused"));
}

TEST_CASE("AGivenPBelowTheCertificateIsProven", "[assump:bmsb]") {
  Problem problem = LoadPlantFile(PlantPath("example"));
  // gamma_x small, gamma_u < C: the certificate is near (k - 1) / (2k) = 1/4 at k = 2.
  const double gamma_x = 1e-4, gamma_u = 0.2;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(3, 3);
  G.diagonal() << gamma_x * gamma_x, gamma_x * gamma_x, gamma_u * gamma_u;
  problem.bmsb.Gamma_sb = G;
  const double certified = CertifyBmsbForProblem(problem, 2, gamma_x, gamma_u).p;
  REQUIRE(certified > 0.1);
  problem.bmsb.p = 0.9 * certified;
  const Quantities q = ComputeQuantities(problem);
  REQUIRE(q.bmsb_at_given.has_value());
  CHECK(q.bmsb_at_given->exact_form);
  CHECK(q.bmsb_at_given->covers_given);
  CHECK(Bmsb(q).detail.find("proven by the certificate") != std::string::npos);
  // Just above the certificate: not covered.
  problem.bmsb.p = certified * (1.0 + 1e-12);
  CHECK_FALSE(ComputeQuantities(problem).bmsb_at_given->covers_given);
}

TEST_CASE("AGammaSbNotOfTheCertificatesFormIsDominatedByItsLargestEigenvalue", "[assump:bmsb]") {
  Problem problem = LoadPlantFile(PlantPath("example"));
  Eigen::MatrixXd G(3, 3);
  G << 0.01, 0.002, 0.0, 0.002, 0.02, 0.0, 0.0, 0.0, 0.005;
  problem.bmsb.Gamma_sb = G;
  const Quantities q = ComputeQuantities(problem);
  REQUIRE(q.bmsb_at_given.has_value());
  CHECK_FALSE(q.bmsb_at_given->exact_form);
  const double lmax = SymmetricEigenvalues(G)(2);
  CHECK(q.bmsb_at_given->certificate.gamma_x == Approx(std::sqrt(lmax)).epsilon(1e-15));
  CHECK(q.bmsb_at_given->certificate.gamma_u == q.bmsb_at_given->certificate.gamma_x);
  CHECK(q.bmsb_at_given->certificate.p ==
        CertifyBmsbForProblem(problem, 2, std::sqrt(lmax), std::sqrt(lmax)).p);
}

TEST_CASE("LawsTheCertificateCannotHandleAreRecordedNotCertified", "[assump:bmsb]") {
  Problem problem = LoadPlantFile(PlantPath("example"));
  problem.w_law = DisturbanceLaw::kStudentT;
  problem.w_dof = 5.0;
  const Quantities q = ComputeQuantities(problem, {.certified_alternative = true});
  CHECK(q.bmsb_source == BmsbSource::kGiven);
  CHECK_FALSE(q.bmsb_at_given.has_value());
  CHECK(q.bmsb_certified == nullptr);
  CHECK_FALSE(q.bmsb_certificate_refused.empty());
  CHECK(Bmsb(q).detail.find("not proven by boundcheck (") != std::string::npos);
  const nlohmann::json j = ToJson(q, problem);
  CHECK(j.at("bmsb").at("certificate_refused").get<std::string>() == q.bmsb_certificate_refused);
  CHECK_FALSE(j.at("bmsb").contains("certified_alternative"));
}

}  // namespace
}  // namespace quantities_bmsb_test
}  // namespace boundcheck::bounds

namespace boundcheck::bounds {
namespace quantities_bmsb_test {
namespace {

TEST_CASE("Tau0PrimeOutsideTheTheoremIsGivenOnlyWhenTheTheoremsEpsilonIsUndefined", "[def:tau_0']") {
  const Problem paper = LoadPlantFile(PlantPath("paper-plant-1"));
  const Quantities q = ComputeQuantities(paper);
  REQUIRE_FALSE(q.epsilon.has_value());  // assump:large-sat-level fails
  REQUIRE(q.tau0_prime_outside_eps.has_value());
  CHECK(*q.tau0_prime_outside_eps == 0.5 * *q.m_q);
  REQUIRE(q.tau0_prime_outside.has_value());
  // def:tau_0': kappa tau >= T_0(delta/2) and e(kappa i, delta/2) <= eps for all i >= tau.
  CHECK(paper.kappa * *q.tau0_prime_outside >= *q.T0_half_delta);
  CHECK(static_cast<double>(*q.tau0_prime_outside) == *q.tau0_prime_outside_approx);
  const nlohmann::json j = ToJson(q, paper);
  CHECK(j["quantities"]["tau0_prime_outside"].get<std::uint64_t>() == *q.tau0_prime_outside);
  CHECK(j["quantities"]["tau0_prime"].is_null());

  const Quantities inside = ComputeQuantities(LoadPlantFile(PlantPath("example")));
  CHECK(inside.epsilon.has_value());
  CHECK_FALSE(inside.tau0_prime_outside_eps.has_value());
  CHECK(ToJson(inside, LoadPlantFile(PlantPath("example")))["quantities"]["tau0_prime_outside"].is_null());
}

}  // namespace
}  // namespace quantities_bmsb_test
}  // namespace boundcheck::bounds
