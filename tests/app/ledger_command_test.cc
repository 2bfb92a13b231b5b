// `boundcheck ledger`: the slack ledger's command (docs/ledger.md): its options and exit
// codes, the JSON against docs/schema/ledger.schema.json (python3's jsonschema, with a
// negative control), the baseline against `bounds --json`, the waterfall's bars against
// the total, determinism across --threads, --from-results as an untrusted input (forged,
// oversized, non-finite, malformed) and --out through the one writer (never deletes, never
// half-writes). Cost: each case runs the command a few times on example-certified with
// --from-results (no simulation, well under a second a run) or with a tiny calibration
// (--trials 150, H = 3000 steps); the file takes about 10-20 s.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace ledger_command_test {
namespace {

namespace fs = std::filesystem;
using boundcheck::testing::Run;
using boundcheck::testing::Slurp;
using boundcheck::testing::TempDir;
using boundcheck::testing::WriteFile;

Run Ledger(const std::string& args, const std::string& env = "") {
  return boundcheck::testing::RunBoundcheck("ledger " + args, env);
}

const std::string kPlant =
    std::string(BOUNDCHECK_SOURCE_DIR) + "/reports/plants/example-certified.toml";
const std::string kSchema = std::string(BOUNDCHECK_SOURCE_DIR) + "/docs/schema/ledger.schema.json";
// A calibration small enough for a test (the envelope's pilot and validation: 2 x 150 trials
// of at most 3000 steps).
const std::string kTiny = " --trials 150 --horizon 3000 --max-horizon 3000 --calibration-start 500";

int ValidateWithPython(const fs::path& document) {
  return boundcheck::testing::ValidateWithJsonSchema(kSchema, document);
}

// A results.json of this plant as `certify` writes it (only the keys --from-results reads),
// from `bounds --json`: the observed quantile 0.4 at every tau of a grid up to 5000.
nlohmann::json SyntheticResults() {
  const Run b = boundcheck::testing::RunBoundcheck("bounds --json " + kPlant);
  REQUIRE(b.rc == 0);
  const nlohmann::json bounds = nlohmann::json::parse(b.out);
  nlohmann::json tau = nlohmann::json::array(), q = nlohmann::json::array();
  for (int t = 0; t <= 5000; t += 250) {
    tau.push_back(t);
    q.push_back(t == 5000 ? 0.4 : 0.5);
  }
  return {{"format", "boundcheck.results"},
          {"version", 1},
          {"plant", {{"name", "example-certified"}}},
          {"settings", {{"mode", "algorithm1"}}},
          {"bounds", {{"quantities", bounds.at("quantities")}}},
          {"simulation", {{"subsampled_norm", {{"tau", tau}, {"quantile_1_minus_delta", q}}}}}};
}

TEST_CASE("LedgerRefusesBadOptionsWithExit2NamingTheValidChoices", "[ledger][cli]") {
  TempDir tmp;
  const std::string out = " --out " + (tmp / "out").string();
  const auto refused = [&](const std::string& args, const std::string& says) {
    INFO(args);
    const Run r = Ledger(kPlant + " " + args + out);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(says) != std::string::npos);
    CHECK(!fs::exists(tmp / "out"));
  };
  // An unknown link id names every valid one.
  refused("--link nope=paper", "bmsb, gram-upper, estim-constants, union-T, estim-envelope, ce-error");
  refused("--link nope=paper", "'nope'");
  refused("--link bmsb", "ID=paper|auto|off|VALUE");
  refused("--link bmsb=sometimes", "but must be paper, auto, off or a finite number");
  refused("--link bmsb=nan", "a finite number");
  refused("--link bmsb=1e400", "a finite number");
  refused("--link bmsb=paper --link bmsb=off", "twice");
  refused("--chains safe,nope", "--chains names 'nope'");
  refused("--chains safe,safe", "twice");
  refused("--order one,sideways", "--order names 'sideways'");
  refused("--eps-policy sometimes", "--eps-policy is 'sometimes'");
  for (const char* a : {"0", "0.7", "-0.1", "abc", "nan", "inf"}) refused(std::string("--alpha ") + a, "--alpha");
  for (const char* t : {"0", "-5", "abc", "inf", "1e999"}) refused(std::string("--tau ") + t, "--tau");
  for (const char* n : {"0", "-1", "abc", "1e3", "99999999999999"}) refused(std::string("--trials ") + n, "--trials");
  refused("--threads 100000", "--threads");
  refused("--scale 0", "--scale");
  refused("--horizon 5000 --max-horizon 4000", "--horizon is 5000, but must be at most --max-horizon");
  refused("--from-results x.json --trials 50", "--from-results");
  refused("--set plant.x0=[1.0]", "plant.x0");
  refused("--perturb bmsb=2", "must name estim-envelope");
  refused("--perturb estim-envelope=0", "FACTOR a number > 0");
  refused("--perturb estim-envelope=abc", "FACTOR a number > 0");
  refused("--perturb estim-envelope=2 --perturb estim-envelope=3", "more than once");
  refused("--from-results x.json --perturb estim-envelope=10", "--from-results");
  CHECK(Ledger("/nonexistent/plant.toml").rc == 2);
  CHECK(Ledger("").rc == 2);
}

TEST_CASE("LedgerJsonMatchesItsSchemaItsBaselineIsBoundsAndTheBarsSumToTheTotal",
          "[ledger][cli][json]") {
  TempDir tmp;
  WriteFile(tmp / "results.json", SyntheticResults().dump());
  const std::string from = " --from-results " + (tmp / "results.json").string();
  const Run r = Ledger(kPlant + from + " --json --chains safe,calibrated,oracle");
  REQUIRE(r.rc == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  CHECK(j["format"] == "boundcheck.ledger");
  CHECK(j["version"] == 1);
  CHECK(j["plant"] == "example-certified");
  CHECK(j["baseline"]["observed_quantile_at_tau"].get<double>() == 0.4);
  // The baseline is `bounds --json`, bit for bit (every link at its paper value).
  const Run b = boundcheck::testing::RunBoundcheck("bounds --json " + kPlant);
  REQUIRE(b.rc == 0);
  const nlohmann::json quantities = nlohmann::json::parse(b.out)["quantities"];
  for (const char* key : {"T0", "tau0_prime", "tau0_prime_approx", "epsilon", "lambda", "beta",
                          "log_K", "bound_sup", "bound_limit"}) {
    INFO(key);
    REQUIRE(quantities.contains(key));
    CHECK(j["baseline"][key] == quantities[key]);
  }
  // One row per link, in proof order, with the design's ids.
  const std::vector<std::string> ids = {"bmsb", "gram-upper", "estim-constants", "union-T",
                                        "estim-envelope", "ce-error", "noise-joint",
                                        "nominal-drift", "drift-ce", "eps-uniform", "growth",
                                        "fold-K", "markov", "bound-time"};
  REQUIRE(j["links"].size() == ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) CHECK(j["links"][i]["id"] == ids[i]);
  // The waterfall's bars (the cumulative steps) add up to the chain's total change.
  const nlohmann::json& chain = j["chains"].contains("calibrated") ? j["chains"]["calibrated"] : j["chains"]["safe"];
  double sum = 0.0;
  for (const nlohmann::json& link : j["links"]) {
    const nlohmann::json& c = link["effect"]["cumulative"];
    if (c.is_null() || c["d_log10"]["tau0_prime"].is_null()) continue;
    sum += c["d_log10"]["tau0_prime"].get<double>();
  }
  const double total = std::log10(chain["final"]["tau0_prime_approx"].get<double>()) -
                       std::log10(j["baseline"]["tau0_prime_approx"].get<double>());
  CHECK(sum == Approx(total).margin(1e-9));
  // Shapley by branch: efficiency (the branches sum to the total).
  for (const auto& [quantity, by_branch] : j["shapley"]["d_log10"].items()) {
    INFO(quantity);
    double s = 0.0;
    for (const auto& [branch, v] : by_branch.items()) {
      if (branch != "total" && v.is_number()) s += v.get<double>();
    }
    if (by_branch.contains("total") && by_branch["total"].is_number()) {
      CHECK(s == Approx(by_branch["total"].get<double>()).margin(1e-9));
    }
  }
  // The static factors sum to log10 tau_0' of their product.
  double terms = 0.0;
  for (const auto& [k, v] : j["factors"]["terms"].items()) terms += v.get<double>();
  CHECK(terms == Approx(j["factors"]["log10_tau0_prime"].get<double>()).margin(1e-9));
  // --from-results: no calibrated substitute was measured.
  for (const nlohmann::json& link : j["links"]) {
    for (const nlohmann::json& s : link["substitutes"]) CHECK(s["class"] != "C");
  }
  WriteFile(tmp / "ledger.json", r.out);
  CHECK(ValidateWithPython(tmp / "ledger.json") == 0);
  // Negative controls: the schema refuses an unknown class, a missing key, an unknown id.
  nlohmann::json broken = j;
  broken["links"][0]["substitutes"] = {{{"class", "Z"}}};
  WriteFile(tmp / "broken.json", broken.dump());
  CHECK(ValidateWithPython(tmp / "broken.json") != 0);
  broken = j;
  broken["baseline"].erase("tau0_prime");
  WriteFile(tmp / "broken.json", broken.dump());
  CHECK(ValidateWithPython(tmp / "broken.json") != 0);
  broken = j;
  broken["links"][0]["id"] = "bmsb2";
  WriteFile(tmp / "broken.json", broken.dump());
  CHECK(ValidateWithPython(tmp / "broken.json") != 0);

  // --shapley-links adds shapley.by_link, which the schema admits.
  const Run links = Ledger(kPlant + from + " --json --shapley-links");
  REQUIRE(links.rc == 0);
  CHECK(nlohmann::json::parse(links.out)["shapley"].contains("by_link"));
  WriteFile(tmp / "links.json", links.out);
  CHECK(ValidateWithPython(tmp / "links.json") == 0);

  // The text table (the default output) says what the issue asks for.
  const Run text = Ledger(kPlant + from);
  REQUIRE(text.rc == 0);
  for (const char* s : {"Table 1a", "Table 1b", "Table 2 (", "Table 3", "Static factors",
                        "stays the certificate", "estim-envelope", "bound-time"}) {
    INFO(s);
    CHECK(text.out.find(s) != std::string::npos);
  }
  // A forced user value is class U and kept out of the safe chain.
  const Run user = Ledger(kPlant + from + " --json --link nominal-drift=-0.7");
  REQUIRE(user.rc == 0);
  const nlohmann::json u = nlohmann::json::parse(user.out);
  bool found = false;
  for (const nlohmann::json& link : u["links"]) {
    if (link["id"] != "nominal-drift") continue;
    for (const nlohmann::json& s : link["substitutes"]) found = found || s["class"] == "U";
  }
  CHECK(found);
  for (const nlohmann::json& id : u["chains"]["safe"]["links"]) CHECK(id != "nominal-drift");
}

// Exit 1 (design §4.4, negative control): the calibrated S-hat inflated tenfold beyond its
// upper confidence bound must FAIL its fresh-trial validation; the substitute is refused
// (validated false, verdict FAIL) and the run says so. The same run unperturbed validates.
TEST_CASE("LedgerExitsOneWhenAnInflatedCalibrationFailsItsValidation", "[ledger][cli][negative]") {
  const Run plain = Ledger(kPlant + kTiny + " --json --chains calibrated");
  const Run inflated = Ledger(kPlant + kTiny + " --json --chains calibrated --perturb estim-envelope=10");
  REQUIRE(plain.rc == 0);
  REQUIRE(inflated.rc == 1);
  const auto envelope = [](const std::string& out) {
    const nlohmann::json doc = nlohmann::json::parse(out);  // alive while its links are read
    for (const nlohmann::json& link : doc.at("links")) {
      if (link.at("id") == "estim-envelope") return link;
    }
    FAIL("no estim-envelope row");
    return nlohmann::json();
  };
  const nlohmann::json p = envelope(plain.out), f = envelope(inflated.out);
  REQUIRE(!p.at("substitutes").empty());
  REQUIRE(!f.at("substitutes").empty());
  CHECK(p.at("substitutes").at(0).at("validation").at("verdict") == "PASS");
  CHECK(f.at("substitutes").at(0).at("validation").at("verdict") == "FAIL");
  CHECK(f.at("substitutes").at(0).at("validated") == false);
  CHECK(inflated.out.find("--perturb estim-envelope=10") != std::string::npos);
}

TEST_CASE("LedgerJsonIsByteIdenticalForAnyThreadCount", "[ledger][cli][determinism]") {
  const Run one = Ledger(kPlant + kTiny + " --json --threads 1 --seed 7");
  const Run two = Ledger(kPlant + kTiny + " --json --threads 2 --seed 7");
  REQUIRE((one.rc == 0 || one.rc == 1));
  CHECK(two.rc == one.rc);
  CHECK(one.out == two.out);
  const nlohmann::json j = nlohmann::json::parse(one.out);
  CHECK(j["settings"]["seed"] == 7);
  CHECK(j["settings"]["trials"] == 150);
}

TEST_CASE("LedgerFromResultsRefusesForgedOversizedAndMalformedFiles", "[ledger][cli][adversarial]") {
  TempDir tmp;
  const nlohmann::json good = SyntheticResults();
  const auto refused = [&](const std::string& name, const std::string& text, const std::string& says) {
    INFO(name);
    WriteFile(tmp / name, text);
    const Run r = Ledger(kPlant + " --from-results " + (tmp / name).string());
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find("--from-results") != std::string::npos);
    CHECK(r.err.find(says) != std::string::npos);
  };
  WriteFile(tmp / "good.json", good.dump());
  CHECK(Ledger(kPlant + " --from-results " + (tmp / "good.json").string()).rc == 0);
  nlohmann::json f = good;
  f["format"] = "boundcheck.bounds";
  refused("format.json", f.dump(), "boundcheck.results");
  f = good;
  f["plant"]["name"] = "another-plant";
  refused("name.json", f.dump(), "plant.name");
  f = good;
  f["bounds"]["quantities"]["tau0_prime_approx"] = 1e5;  // a forged baseline
  refused("tau0.json", f.dump(), "tau0_prime_approx");
  f = good;
  f["bounds"]["quantities"]["log_K"] = "12";
  refused("logk.json", f.dump(), "log_K");
  f = good;
  f["simulation"]["subsampled_norm"]["quantile_1_minus_delta"][3] = -1.0;
  refused("negative.json", f.dump(), "quantile_1_minus_delta[3]");
  f = good;
  f["simulation"]["subsampled_norm"]["tau"][4] = 0;
  refused("order.json", f.dump(), "tau[4]");
  f = good;
  f["simulation"]["subsampled_norm"]["tau"].push_back(6000);
  refused("lengths.json", f.dump(), "one length");
  // Non-finite and malformed JSON: the untrusted reader's rules (lib/untrusted_json.h).
  std::string text = good.dump();
  text.replace(text.find("0.4"), 3, "1e400");
  refused("huge.json", text, "--from-results");
  refused("nan.json", boundcheck::testing::Replaced(good.dump(), "0.4", "NaN"), "--from-results");
  refused("dup.json", "{\"format\": \"boundcheck.results\", \"format\": \"x\"}", "--from-results");
  refused("deep.json", std::string(200, '[') + std::string(200, ']'), "--from-results");
  refused("truncated.json", good.dump().substr(0, 100), "--from-results");
  refused("nul.json", std::string("{\"format\"\0: 1}", 14), "--from-results");
  refused("array.json", "[1, 2, 3]", "--from-results");
  // Oversized: refused by its size before it is read.
  {
    std::ofstream big(tmp / "big.json");
    big << "{\"pad\": \"" << std::string(17u << 20, 'x') << "\"}";
  }
  const Run big = Ledger(kPlant + " --from-results " + (tmp / "big.json").string());
  CHECK(big.rc == 2);
  CHECK(big.err.find("bytes") != std::string::npos);
  // Not a regular file: a folder and a FIFO (which must not block).
  CHECK(Ledger(kPlant + " --from-results " + tmp.path().string()).rc == 2);
  REQUIRE(::mkfifo((tmp / "fifo").c_str(), 0600) == 0);
  const Run fifo = Ledger(kPlant + " --from-results " + (tmp / "fifo").string());
  CHECK(fifo.rc == 2);
  CHECK(fifo.err.find("regular file") != std::string::npos);
  CHECK(Ledger(kPlant + " --from-results " + (tmp / "missing.json").string()).rc == 2);
}

TEST_CASE("LedgerOutWritesAFolderAndNeverDeletesOrHalfWrites", "[ledger][cli][out]") {
  TempDir tmp;
  WriteFile(tmp / "results.json", SyntheticResults().dump());
  const std::string from = " --from-results " + (tmp / "results.json").string();
  const fs::path out = tmp / "ledger";
  const Run r = Ledger(kPlant + from + " --out " + out.string());
  REQUIRE(r.rc == 0);
  for (const char* f : {"ledger.json", "ledger.md", "ledger.txt", "fig-ledger-waterfall.svg",
                        "fig-ledger-waterfall.dat", "fig-ledger-waterfall.gp",
                        "fig-ledger-tornado.svg", "fig-ledger-tornado.dat", "fig-ledger-tornado.gp"}) {
    INFO(f);
    CHECK(fs::exists(out / f));
  }
  CHECK(Slurp(out / "fig-ledger-waterfall.svg").find("</svg>") != std::string::npos);
  const std::string md = Slurp(out / "ledger.md");
  CHECK(md.find("# Slack ledger (theorem:stability-bound-all-epsilon)") == 0);
  CHECK(md.find("![") != std::string::npos);
  CHECK(md.find("stays the certificate") != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(Slurp(out / "ledger.json"));
  CHECK(j["format"] == "boundcheck.ledger");
  // Its own folder is replaced; the output is the same.
  const std::string before = Slurp(out / "ledger.json");
  REQUIRE(Ledger(kPlant + from + " --out " + out.string()).rc == 0);
  CHECK(Slurp(out / "ledger.json") == before);
  // A folder of the user's is refused, byte for byte as it was.
  fs::create_directory(tmp / "mine");
  WriteFile(tmp / "mine" / "notes.txt", "my notes\n");
  const Run mine = Ledger(kPlant + from + " --out " + (tmp / "mine").string());
  CHECK(mine.rc == 2);
  CHECK(Slurp(tmp / "mine" / "notes.txt") == "my notes\n");
  CHECK(std::distance(fs::directory_iterator(tmp / "mine"), fs::directory_iterator()) == 1);
  // A user's file inside our folder makes it the user's again.
  WriteFile(out / "mine.txt", "x\n");
  CHECK(Ledger(kPlant + from + " --out " + out.string()).rc == 2);
  CHECK(Slurp(out / "ledger.json") == before);
  fs::remove(out / "mine.txt");
  // Never an input: the folder holding the plant or the results file.
  CHECK(Ledger(kPlant + from + " --out " + tmp.path().string()).rc == 2);
  CHECK(fs::exists(tmp / "results.json"));
  // A figure that cannot be drawn (gnuplot failing) commits nothing: the old folder stays,
  // and no staging folder is left beside it.
  const Run failed = Ledger(kPlant + from + " --out " + out.string(), "BOUNDCHECK_GNUPLOT=/bin/false");
  CHECK(failed.rc == 2);
  CHECK(Slurp(out / "ledger.json") == before);
  for (const auto& e : fs::directory_iterator(tmp.path())) {
    CHECK(e.path().filename().string().find(".tmp-") == std::string::npos);
  }
  // And a new folder that could not be completed does not appear.
  CHECK(Ledger(kPlant + from + " --out " + (tmp / "new").string(), "BOUNDCHECK_GNUPLOT=/bin/false").rc == 2);
  CHECK(!fs::exists(tmp / "new"));
}

TEST_CASE("CertifyLedgerAddsTheSectionTheFiguresAndTheResultsKey", "[ledger][cli][certify]") {
  TempDir tmp;
  const fs::path out = tmp / "report";
  const Run r = boundcheck::testing::RunBoundcheck(
      "certify " + kPlant + " --trials 50 --horizon 400 --no-checks --deterministic --ledger --out " +
      out.string());
  REQUIRE(r.rc == 0);
  for (const char* f : {"ledger.md", "fig-ledger-waterfall.svg", "fig-ledger-tornado.svg"}) {
    INFO(f);
    CHECK(fs::exists(out / f));
  }
  const std::string md = Slurp(out / "report.md");
  const std::size_t section = md.find("Slack ledger (");
  REQUIRE(section != std::string::npos);
  CHECK(md.find("(fig-ledger-waterfall.svg)") != std::string::npos);
  CHECK(md.find("[ledger.md](ledger.md)") != std::string::npos);
  // The summary's one sentence (before the section): which step costs most, and how much.
  const std::size_t sentence = md.find(" orders of τ_0' (class ");
  CHECK(sentence < section);
  CHECK(md.find("--ledger`") != std::string::npos);  // the reproduce line keeps it
  const nlohmann::json j = nlohmann::json::parse(Slurp(out / "results.json"));
  REQUIRE(j.contains("ledger"));
  CHECK(!j["ledger"].contains("settings"));
  CHECK(!j["ledger"].contains("plant"));
  CHECK(j["ledger"]["links"].size() == 14);
  CHECK(j["ledger"]["baseline"]["tau0_prime_approx"] == j["bounds"]["quantities"]["tau0_prime_approx"]);
  CHECK(boundcheck::testing::ValidateWithJsonSchema(
            std::string(BOUNDCHECK_SOURCE_DIR) + "/docs/schema/results.schema.json",
            out / "results.json") == 0);
  // Its results.json is a --from-results input of the ledger command.
  CHECK(Ledger(kPlant + " --from-results " + (out / "results.json").string()).rc == 0);
  // Without --ledger the section says only that it was not computed, and no key.
  const fs::path plain = tmp / "plain";
  REQUIRE(boundcheck::testing::RunBoundcheck("certify " + kPlant +
                                             " --trials 50 --horizon 400 --no-checks --deterministic --out " +
                                             plain.string())
              .rc == 0);
  CHECK(Slurp(plain / "report.md").find("Not computed in this run: `certify --ledger` adds it") !=
        std::string::npos);
  CHECK(!nlohmann::json::parse(Slurp(plain / "results.json")).contains("ledger"));
  CHECK(!fs::exists(plain / "ledger.md"));
}

}  // namespace
}  // namespace ledger_command_test
