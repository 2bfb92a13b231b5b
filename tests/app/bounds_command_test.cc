// `boundcheck bounds` with the BMSB certificate ([bmsb] certify = true,
// bounds/bmsb_select.h): its JSON carries the certificate, and a plant the
// certificate does not cover is a bad input (exit 2). The library side of the
// certificate is tested in tests/bounds/bmsb_select_test.cc.
#include <catch2/catch.hpp>

#include <string>

#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace bounds_command_test {
namespace {

using namespace boundcheck::testing;  // tests/test_support.h

TEST_CASE("BoundsJsonCarriesTheCertificate", "[assump:bmsb][cli]") {
  const Run run = RunBoundcheck("bounds --json " + CommittedPlant("example-certified.toml"));
  REQUIRE(run.rc == 0);
  const auto j = nlohmann::json::parse(run.out);
  const auto& b = j.at("bmsb");
  CHECK(b.at("source") == "certified");
  for (const char* key : {"k", "gamma_x", "gamma_u", "p", "target", "target_value", "Gamma_sb",
                          "p_upper", "cells", "search"}) {
    INFO(key);
    CHECK(b.contains(key));
  }
  CHECK(b.at("target") == "T0");
  CHECK(b.at("target_value").get<double>() == j.at("quantities").at("T0").get<double>());
  CHECK(b.at("p").get<double>() > 0.0);
  CHECK(b.at("search").at("evaluations").get<int>() > 0);
  // The state directions the certificate used: the noise's here (sigma_B = 0) ...
  CHECK(b.at("directions") == "noise");
  CHECK(b.at("sigma_B").get<double>() == 0.0);
  // ... and the propagated ones, with sigma_B > 0, for the plant that asks for them.
  const Run corner = RunBoundcheck("bounds --json " + CommittedPlant("informative-corner.toml"));
  REQUIRE(corner.rc == 0);
  const auto corner_json = nlohmann::json::parse(corner.out);
  const auto& c = corner_json.at("bmsb");
  CHECK(c.at("source") == "certified");
  CHECK(c.at("directions") == "propagated");
  CHECK(c.at("sigma_B").get<double>() > 0.0);

  // The refusal is a bad input: exit code 2 with the certificate's message.
  TempDir tmp;
  const auto path = tmp / "t.toml";
  WriteFile(path, Replaced(Slurp(CommittedPlant("example-certified.toml")), "law = \"gaussian\"",
                           "law = \"student-t\"\ndof = 5"));
  const Run refused = RunBoundcheck("bounds --json " + path.string());
  CHECK(refused.rc == 2);
  CHECK(refused.err.find("CertifyBmsb: the disturbance law is student-t, but must be gaussian") !=
        std::string::npos);
}

}  // namespace
}  // namespace bounds_command_test
