// What the anytime design saves (issue 28 item 7, docs/checker.md "Anytime-valid
// probability checks"), as ratios measured in one run: the wall time of
//   boundcheck certify PLANT --out DIR --force          (anytime, the default)
// against the same with --stopping fixed (one look at each claim's budget), for
// reports/plants/example.toml (target >= 5x) and bench/plants/plant3x2.toml, with the
// verdict of every claim of both runs side by side (they must agree), the trials each
// design used, the machine's load and its vector instruction set. The two designs
// alternate (`bench_stopping [PAIRS]`, default 1 pair: a fixed certify of example.toml
// takes about a minute on two free cores), and each figure is the best of its runs.
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

// Wall seconds of `command` (stdout and stderr discarded); exits on failure. Exit code
// 1 or 4 (a FAILed claim, an inapplicable theorem) are results, not failures.
double TimeCommand(const std::string& command) {
  const std::string line = command + " > /dev/null 2>&1";
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(line.c_str());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code != 0 && code != 1 && code != 4) {
    std::fprintf(stderr, "bench_stopping: failed (exit %d): %s\n", code, command.c_str());
    std::exit(1);
  }
  return seconds;
}

struct Outcome {
  std::map<std::string, std::string> verdicts;  // claim -> verdict
  long long trials = 0;                         // of the probability claims
};

Outcome ReadOutcome(const std::filesystem::path& results) {
  std::ifstream in(results);
  const nlohmann::json j = nlohmann::json::parse(in);
  Outcome o;
  for (const auto& c : j.at("checks").at("checks")) {
    o.verdicts[c.at("claim").get<std::string>()] = c.at("verdict").get<std::string>();
    // The claims that run under the stopping design (the BMSB tests keep their own).
    const std::string claim = c.at("claim").get<std::string>();
    if (c.value("kind", "") == "probability" && claim.rfind("assump:bmsb", 0) != 0) {
      o.trials += c.at("trials").get<long long>();
    }
  }
  return o;
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return fmt::format("{} {} {}", one, five, fifteen);
}

std::string Isa() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) == 0) {
      if (line.find(" avx512f") != std::string::npos) return "AVX-512 (avx512f) CPU";
      if (line.find(" avx2") != std::string::npos) return "AVX2 CPU";
      return "x86-64 CPU without AVX2";
    }
  }
  return "unknown CPU";
}

}  // namespace

int main(int argc, char** argv) {
  const int pairs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 1;
  const std::string bc = BOUNDCHECK_BINARY;
  const std::string source = BOUNDCHECK_SOURCE_DIR;  // bench/CMakeLists.txt
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / fmt::format("bench_stopping_{}", getpid());
  std::filesystem::create_directories(dir);
  std::printf("bench_stopping: certify at default settings, anytime against --stopping fixed; "
              "%d pair(s), best of each; load before: %s; %s\n",
              pairs, LoadAverage().c_str(), Isa().c_str());
  bool all_agree = true;
  struct Plant {
    std::string name, path;
    double target;
  };
  const std::vector<Plant> plants = {
      {"example", source + "/reports/plants/example.toml", 5.0},
      {"plant3x2", source + "/bench/plants/plant3x2.toml", 0.0}};
  for (const Plant& p : plants) {
    double anytime = std::numeric_limits<double>::infinity(), fixed = anytime;
    const std::filesystem::path out_a = dir / (p.name + "-anytime"),
                                out_f = dir / (p.name + "-fixed");
    for (int i = 0; i < pairs; ++i) {
      anytime = std::min(anytime, TimeCommand(fmt::format("{} certify {} --out {} --force", bc,
                                                          p.path, out_a.string())));
      fixed = std::min(fixed, TimeCommand(fmt::format("{} certify {} --out {} --force --stopping fixed",
                                                      bc, p.path, out_f.string())));
    }
    const Outcome a = ReadOutcome(out_a / "results.json");
    const Outcome f = ReadOutcome(out_f / "results.json");
    int differ = 0;
    for (const auto& [claim, verdict] : f.verdicts) {
      const auto it = a.verdicts.find(claim);
      if (it == a.verdicts.end() || it->second != verdict) {
        ++differ;
        std::printf("  %s: %s: fixed %s, anytime %s\n", p.name.c_str(), claim.c_str(),
                    verdict.c_str(), it == a.verdicts.end() ? "missing" : it->second.c_str());
      }
    }
    all_agree = all_agree && differ == 0 && a.verdicts.size() == f.verdicts.size();
    std::printf("%-9s anytime %7.1f s, fixed %7.1f s: %5.2fx faster%s; probability-claim "
                "trials %lld against %lld; verdicts %s\n",
                p.name.c_str(), anytime, fixed, fixed / anytime,
                p.target > 0 ? fmt::format(" (target >= {:g}x)", p.target).c_str() : "",
                a.trials, f.trials,
                differ == 0 ? fmt::format("all {} the same", f.verdicts.size()).c_str()
                            : fmt::format("{} differ", differ).c_str());
    // Amdahl: both runs do the same work outside the probability claims (the searches,
    // the expectation claims, the BMSB tests, certify's own simulation and figures). A
    // line through the two (trials, seconds) points splits each run into that shared
    // part S and a per-trial cost c; no stopping rule can make the anytime run faster
    // than S, so fixed / S bounds the ratio (a loose bound: a PASS with no violation
    // needs about ln(m / alpha) / -ln(1 - delta) trials per claim whatever the rule).
    if (f.trials > a.trials) {
      const double c = (fixed - anytime) / double(f.trials - a.trials);
      const double shared = anytime - c * double(a.trials);
      std::printf("%-9s shared work (a line through both runs) %.1f s, %.3g s per probability-claim "
                  "trial: no stopping rule exceeds %.2fx here\n",
                  "", shared, c, shared > 0 ? fixed / shared : 0.0);
      // What the stopping rule itself gains (the probability claims' part of each run), and
      // the shared work at which today's trials would give the 5x target: S + P_f >= 5 (S + P_a).
      const double pf = fixed - shared, pa = anytime - shared;
      if (pa > 0.0) {
        std::printf("%-9s the probability claims alone: %.1f s against %.1f s, %.2fx; 5x overall with "
                    "these trials needs the shared work <= %.2f s\n",
                    "", pa, pf, pf / pa, std::max(0.0, (pf - 5.0 * pa) / 4.0));
      }
    }
  }
  std::printf("load after: %s\n", LoadAverage().c_str());
  std::filesystem::remove_all(dir);
  return all_agree ? 0 : 1;
}
