#include "app/report/report_writer.h"

#include <sys/utsname.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "bounds/estimation.h"
#include "bounds/quantities_io.h"
#include "app/report/figure.h"
#include "lib/errors.h"
#include "lib/linalg.h"
#include "lib/sim/quantile.h"

namespace boundcheck::report {
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Points per decade of the bound curves' log grids: smooth enough on a
// 800-pixel figure spanning ~20 decades.
constexpr int kBoundGridPointsPerDecade = 10;
// The Theorem 2 bound is drawn out to this multiple of tau_0' (it reaches its
// limit near (ln K - ln N3) / -ln lambda, a small multiple of tau_0').
constexpr double kBoundCurveTauFactor = 1e3;
// e(T) is drawn out to this multiple of T_0 (or the horizon, if larger).
constexpr double kEstimationCurveT0Factor = 100.0;
// Linear grid points added to the simulator's log grid, so that the |X_t|
// figure (linear axes, as in sec:sim) is drawn from enough points.
constexpr int kLinearGridPoints = 200;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

std::string Cell(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

std::string Join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? sep : "") + parts[i];
  return out;
}

std::string Opt(const std::optional<double>& v) { return v ? FormatNumber(*v) : "—"; }
std::string Opt(const std::optional<std::uint64_t>& v) { return v ? fmt::format("{}", *v) : "—"; }

std::string ShellWord(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789-_=.,:/+") == std::string::npos) {
    return s;
  }
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''"; else out += c;
  }
  return out + "'";
}

std::string RunCommand(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return "";
  std::string out;
  char buffer[256];
  while (std::fgets(buffer, sizeof buffer, pipe)) out += buffer;
  if (pclose(pipe) != 0) return "";
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

RunInfo MachineInfo(const CertifyOptions& options, int threads) {
  RunInfo info;
  if (!options.source_dir.empty()) {
    const std::string dir = ShellWord(options.source_dir);
    const std::string head = RunCommand("git -C " + dir + " rev-parse HEAD 2>/dev/null");
    if (!head.empty()) {
      const std::string dirty =
          RunCommand("git -C " + dir + " status --porcelain --untracked-files=no 2>/dev/null");
      info.git_commit = head + (dirty.empty() ? "" : " (with uncommitted changes)");
    }
  }
  struct utsname u {};
  if (uname(&u) == 0) info.machine = fmt::format("{} {} {}", u.sysname, u.release, u.machine);
  info.nproc = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  info.threads = threads;
  return info;
}

// Log grid 10^(k/p) on [lo, hi], plus lo and hi.
std::vector<double> LogGrid(double lo, double hi, int per_decade) {
  std::vector<double> out{lo};
  const int k0 = static_cast<int>(std::ceil(std::log10(lo) * per_decade));
  const int k1 = static_cast<int>(std::floor(std::log10(hi) * per_decade));
  for (int k = k0; k <= k1; ++k) {
    const double v = std::pow(10.0, static_cast<double>(k) / per_decade);
    if (v > lo && v < hi) out.push_back(v);
  }
  out.push_back(hi);
  return out;
}

Curve TheoremBoundCurve(const bounds::Quantities& q, double delta) {
  Curve c;
  if (!bounds::TheoremBoundAt(q, delta, 0.0) || !q.tau0_prime_approx || !q.lambda || !q.log_K ||
      !q.log_N3) {
    return c;
  }
  const double tau_max = std::max(10.0, kBoundCurveTauFactor * *q.tau0_prime_approx);
  std::vector<double> taus = LogGrid(1.0, tau_max, kBoundGridPointsPerDecade);
  // Where K lambda^tau = N3: the bound falls from ~ln K to its limit there,
  // within a relative width far below one decade; resolve it.
  const double tau_c = (*q.log_K - *q.log_N3) / -std::log(*q.lambda);
  if (std::isfinite(tau_c) && tau_c > 1.0 && tau_c < tau_max) {
    for (int j = 1; j <= 32; ++j) {
      const double r = std::pow(10.0, -0.5 * j);
      taus.push_back(tau_c * (1.0 - r));
      taus.push_back(tau_c * (1.0 + r));
    }
    taus.push_back(tau_c);
  }
  std::sort(taus.begin(), taus.end());
  taus.erase(std::unique(taus.begin(), taus.end()), taus.end());
  // tau = 0 is drawn at x = 1 (log axis); tau = 1 itself is then left out.
  c.x.push_back(1.0);
  c.y.push_back(*bounds::TheoremBoundAt(q, delta, 0.0));
  for (double tau : taus) {
    if (tau <= 1.0) continue;
    const std::optional<double> b = bounds::TheoremBoundAt(q, delta, tau);
    if (b) {
      c.x.push_back(tau);
      c.y.push_back(*b);
    }
  }
  return c;
}

Curve EstimationBoundCurve(const Problem& p, const bounds::Quantities& q, std::int64_t horizon,
                           std::string* missing) {
  Curve c;
  if (!q.bmsb_k || !q.bmsb_p || !q.Gamma_sb) {
    *missing = "no BMSB constants (assump:bmsb): e(T, δ, x0) of def:e is undefined";
    return c;
  }
  if (!q.subgaussian_proxy) {
    *missing = "W has no sub-Gaussian variance proxy (assump:disturbance): e(T, δ, x0) is undefined";
    return c;
  }
  const bounds::EstimationInputs in = *bounds::EstimationInputsOf(p, q);
  double t_max = static_cast<double>(std::max<std::int64_t>(horizon, 10));
  if (q.T0) t_max = std::max(t_max, kEstimationCurveT0Factor * static_cast<double>(*q.T0));
  std::vector<double> ts = LogGrid(1.0, t_max, kBoundGridPointsPerDecade);
  if (q.T0) ts.push_back(static_cast<double>(*q.T0));
  ts.push_back(static_cast<double>(horizon));
  std::sort(ts.begin(), ts.end());
  ts.erase(std::unique(ts.begin(), ts.end()), ts.end());
  for (double T : ts) {
    c.x.push_back(T);
    c.y.push_back(bounds::E(T, p.delta, in));
  }
  return c;
}

SimulationSummary Summarise(sim::Result r, double delta) {
  SimulationSummary s;
  const double ps[3] = {0.5, 0.9, 1.0 - delta};
  for (std::size_t g = 0; g < r.t_grid.size(); ++g) {
    const std::vector<double> v = sim::Quantiles(r.StateNormAt(g), std::span<const double>(ps, 2));
    s.t.push_back(static_cast<double>(r.t_grid[g]));
    s.state_median.push_back(v[0]);
    s.state_p90.push_back(v[1]);
    if (!r.estimation_error.empty() && r.t_grid[g] >= 1) {
      s.estimation_t.push_back(static_cast<double>(r.t_grid[g]));
      s.estimation_q.push_back(sim::Quantile(r.EstimationErrorAt(g), 1.0 - delta));
    }
  }
  for (std::size_t g = 0; g < r.tau_grid.size(); ++g) {
    const std::vector<double> v = sim::Quantiles(r.SubsampledNormAt(g), ps);
    s.tau.push_back(static_cast<double>(r.tau_grid[g]));
    s.subsampled_median.push_back(v[0]);
    s.subsampled_p90.push_back(v[1]);
    s.subsampled_q.push_back(v[2]);
  }
  for (double u : r.max_control_norm) s.max_control_norm = std::max(s.max_control_norm, u);
  s.result = std::move(r);
  return s;
}

int ResolvedThreads(int threads) {
  return threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

std::string ModeName(const CertifyData& d) {
  return d.options.uncontrolled ? "uncontrolled (U_t = 0)" : "Algorithm 1 (alg:control-algorithm)";
}

const bounds::AssumptionStatus* FindAssumption(const bounds::Quantities& q, const std::string& id) {
  for (const auto& a : q.assumptions) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

std::vector<const bounds::AssumptionStatus*> FailingAssumptions(const bounds::Quantities& q) {
  std::vector<const bounds::AssumptionStatus*> out;
  for (const auto& a : q.assumptions) {
    if (a.required_by_theorem && !a.holds) out.push_back(&a);
  }
  return out;
}

// What would make a failing assumption hold, in words.
std::string WhatWouldSatisfy(const bounds::AssumptionStatus& a, const bounds::Quantities& q,
                             const Problem& p) {
  if (a.id == "assump:large-sat-level") {
    std::string s = fmt::format(
        "D/‖R_*^†‖ must exceed M_V̄ + M_W̄ = {}. ",
        FormatNumber(q.M_Vbar + q.M_Wbar));
    if (q.min_u_max_fixed_C) {
      s += fmt::format("With C = {} fixed it holds for u_max > {} (this plant: u_max = {}). ",
                       FormatNumber(p.C), FormatNumber(*q.min_u_max_fixed_C), FormatNumber(p.u_max));
    }
    if (q.min_u_max_fixed_ratio) {
      s += fmt::format("With C/u_max = {} fixed it holds for u_max > {}.", FormatNumber(p.C / p.u_max),
                       FormatNumber(*q.min_u_max_fixed_ratio));
    } else if (!q.min_u_max_fixed_ratio_note.empty()) {
      s += fmt::format("With C/u_max = {} fixed: {}.", FormatNumber(p.C / p.u_max),
                       q.min_u_max_fixed_ratio_note);
    }
    return s;
  }
  if (a.id == "assump:reachable/norm") {
    return fmt::format("the theorem needs ‖A‖ ≤ 1 (here ‖A‖ = {}); no setting of Algorithm 1 "
                       "changes this",
                       FormatNumber(q.norm_A));
  }
  if (a.id == "assump:reachable/rank") {
    return fmt::format("R_κ(A, B) must have rank n = {}: choose κ ≥ the controllability index "
                       "({}), or a controllable (A, B)",
                       q.n, q.controllability_index);
  }
  if (a.id == "assump:disturbance") return "W must be sub-Gaussian, e.g. law = \"gaussian\"";
  if (a.id == "assump:bmsb") {
    return "give the BMSB constants ([bmsb] k, gamma_sb, p) or set [bmsb] certify = true";
  }
  if (a.id == "F5:nonsingular-A") return "A must be nonsingular (ERRATA F5)";
  return "see the numbers above";
}

std::string FailingAssumptionsSentence(const CertifyData& d) {
  std::vector<std::string> parts;
  for (const auto* a : FailingAssumptions(d.quantities)) {
    parts.push_back(a->margin ? fmt::format("{} fails (margin {})", a->id, FormatNumber(*a->margin))
                              : fmt::format("{} fails", a->id));
  }
  return Join(parts, "; ");
}

struct CheckCounts {
  int pass = 0, fail = 0, inconclusive = 0, not_applicable = 0;
};
CheckCounts CountVerdicts(const checks::RunReport& r) {
  CheckCounts c;
  for (const auto& x : r.results) {
    switch (x.verdict) {
      case checks::Verdict::kPass: ++c.pass; break;
      case checks::Verdict::kFail: ++c.fail; break;
      case checks::Verdict::kInconclusive: ++c.inconclusive; break;
      case checks::Verdict::kNotApplicable: ++c.not_applicable; break;
    }
  }
  return c;
}

std::string CountsText(const CheckCounts& c) {
  return fmt::format("{} PASS, {} FAIL, {} INCONCLUSIVE, {} NOT-APPLICABLE", c.pass, c.fail,
                     c.inconclusive, c.not_applicable);
}

std::string JsonValueText(const nlohmann::json& v) {
  if (v.is_null()) return "—";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_unsigned()) return fmt::format("{}", v.get<std::uint64_t>());
  if (v.is_number_integer()) return fmt::format("{}", v.get<std::int64_t>());
  if (v.is_number_float()) return FormatNumber(v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

nlohmann::json JsonArray(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json());
  return a;
}

// Index of the largest ratio a[i] / b(x[i]) (for "closest approach" lines).
struct Approach {
  double ratio = kNaN;
  double at = kNaN;
};

Approach ClosestApproach(const std::vector<double>& x, const std::vector<double>& observed,
                         const std::function<std::optional<double>(double)>& bound) {
  Approach best;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::optional<double> b = bound(x[i]);
    if (!b || !(*b > 0) || !std::isfinite(observed[i])) continue;
    const double r = observed[i] / *b;
    if (std::isnan(best.ratio) || r > best.ratio) {
      best.ratio = r;
      best.at = x[i];
    }
  }
  return best;
}

}  // namespace

// ---------------------------------------------------------------------------
// Formatting
// ---------------------------------------------------------------------------

std::string FormatNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "+inf" : "-inf";
  if (value == 0.0) return "0";  // also -0
  return fmt::format("{:.6g}", value);
}

std::string FormatMatrix(const Eigen::MatrixXd& M) {
  std::vector<std::string> rows;
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    std::vector<std::string> row;
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(FormatNumber(M(i, j)));
    rows.push_back("[" + Join(row, ", ") + "]");
  }
  return "[" + Join(rows, ", ") + "]";
}

std::string FormatVector(const Eigen::VectorXd& v) {
  std::vector<std::string> parts;
  for (Eigen::Index i = 0; i < v.size(); ++i) parts.push_back(FormatNumber(v(i)));
  return "[" + Join(parts, ", ") + "]";
}

nlohmann::json RoundNumbers(const nlohmann::json& json, int digits) {
  if (json.is_number_float()) {
    const double v = json.get<double>();
    if (!std::isfinite(v)) return nullptr;
    return std::stod(fmt::format("{:.{}g}", v, digits));
  }
  if (json.is_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& x : json) out.push_back(RoundNumbers(x, digits));
    return out;
  }
  if (json.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (auto it = json.begin(); it != json.end(); ++it) out[it.key()] = RoundNumbers(it.value(), digits);
    return out;
  }
  return json;
}

std::string StripRunSection(const std::string& markdown) {
  std::istringstream in(markdown);
  std::string line, out;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line == kRunSectionBegin) inside = true;
    if (!inside) out += line + "\n";
    if (line == kRunSectionEnd) inside = false;
  }
  return out;
}

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("cannot read '{}'", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteTextFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw InputError(fmt::format("cannot write '{}'", path.string()));
}

// ---------------------------------------------------------------------------
// Validation and the run
// ---------------------------------------------------------------------------

void ValidateCertifyOptions(const CertifyOptions& o) {
  if (o.trials && *o.trials < 1) {
    throw InputError(fmt::format("certify: --trials is {}, but must be >= 1", *o.trials));
  }
  if (o.horizon && *o.horizon < 1) {
    throw InputError(fmt::format("certify: --horizon is {}, but must be >= 1", *o.horizon));
  }
  if (o.threads < 0) {
    throw InputError(fmt::format("certify: --threads is {}, but must be >= 0 (0: all cores)", o.threads));
  }
  if (!(o.scale > 0.0) || !std::isfinite(o.scale)) {
    throw InputError(fmt::format("certify: --scale is {}, but must be finite and > 0", o.scale));
  }
  if (!(o.alpha > 0.0 && o.alpha < 0.5)) {
    throw InputError(fmt::format("certify: --alpha is {}, but must be in (0, 0.5)", o.alpha));
  }
  for (const std::string& label : o.claims) {
    if (!checks::FindCheck(label)) {
      std::vector<std::string> known;
      for (const auto& spec : checks::AllChecks()) known.push_back(spec.label);
      throw InputError(fmt::format("certify: --claims '{}' is not a registered check (registered: {})",
                                   label, Join(known, ", ")));
    }
  }
  for (const std::string& text : o.perturb) {
    const auto [label, factor] = checks::ParsePerturbation(text);
    (void)factor;
    if (!checks::FindCheck(label)) {
      throw InputError(fmt::format("certify: --perturb '{}': '{}' is not a registered check", text, label));
    }
  }
}

CertifyData RunCertify(const Problem& problem, std::string plant_text, const CertifyOptions& options,
                       const Progress& progress) {
  ValidateCertifyOptions(options);
  const auto start = std::chrono::steady_clock::now();
  const auto phase = [&](const std::string& what) {
    if (progress.phase) progress.phase(what);
  };
  CertifyData d;
  d.problem = problem;
  if (options.trials) d.problem.simulation.trials = *options.trials;
  if (options.horizon) d.problem.simulation.horizon = *options.horizon;
  if (options.seed) d.problem.simulation.seed = *options.seed;
  d.plant_text = std::move(plant_text);
  d.options = options;
  const int threads = ResolvedThreads(options.threads);

  phase("bounds");
  auto t0 = std::chrono::steady_clock::now();
  d.quantities = bounds::ComputeQuantities(d.problem, {.certified_alternative = true});
  d.theorem_bound = TheoremBoundCurve(d.quantities, d.problem.delta);
  d.estimation_bound = EstimationBoundCurve(d.problem, d.quantities, d.problem.simulation.horizon,
                                            &d.estimation_bound_missing);
  const double seconds_bounds = Seconds(t0);

  phase("simulation");
  t0 = std::chrono::steady_clock::now();
  sim::Options so;
  so.mode = options.uncontrolled ? sim::Mode::kUncontrolled : sim::Mode::kAlgorithm1;
  so.trials = d.problem.simulation.trials;
  so.horizon = d.problem.simulation.horizon;
  so.seed = d.problem.simulation.seed;
  so.threads = threads;
  so.estimation_error = true;
  const std::int64_t T = d.problem.simulation.horizon;
  const std::int64_t blocks = T / d.problem.kappa;
  for (int k = 1; k < kLinearGridPoints; ++k) {
    so.times.push_back(T * k / kLinearGridPoints);
    if (blocks > 0) so.block_times.push_back(blocks * k / kLinearGridPoints);
  }
  std::sort(so.times.begin(), so.times.end());
  so.times.erase(std::unique(so.times.begin(), so.times.end()), so.times.end());
  std::sort(so.block_times.begin(), so.block_times.end());
  so.block_times.erase(std::unique(so.block_times.begin(), so.block_times.end()), so.block_times.end());
  if (progress.simulation) so.progress = progress.simulation;
  d.simulation = Summarise(sim::Simulate(d.problem, so), d.problem.delta);
  const double seconds_simulation = Seconds(t0);

  t0 = std::chrono::steady_clock::now();
  if (options.no_checks) {
    d.checks_skipped = "--no-checks was given";
  } else if (options.uncontrolled) {
    d.checks_skipped = "--uncontrolled: the claims are about Algorithm 1, not about U_t = 0";
  } else {
    phase("checks");
    checks::CheckContext ctx;
    ctx.problem = &d.problem;
    ctx.quantities = &d.quantities;  // computed once above
    ctx.alpha = options.alpha;
    ctx.seed = d.problem.simulation.seed;
    ctx.threads = threads;
    ctx.size_scale = options.scale;
    for (const std::string& text : options.perturb) {
      const auto [label, factor] = checks::ParsePerturbation(text);
      ctx.perturb[label] = factor;
    }
    d.checks = checks::RunChecks(ctx, options.claims);
  }
  const double seconds_checks = Seconds(t0);

  d.run = MachineInfo(options, threads);
  d.run.seconds_bounds = seconds_bounds;
  d.run.seconds_simulation = seconds_simulation;
  d.run.seconds_checks = seconds_checks;
  d.run.seconds_total = Seconds(start);
  return d;
}

int ExitCodeOf(const CertifyData& d) {
  if (d.checks && CountVerdicts(*d.checks).fail > 0) return kExitCheckFailed;
  if (!d.quantities.TheoremApplies()) return kExitNotApplicable;
  return kExitOk;
}

std::string VerdictLine(const CertifyData& d) {
  const bool applies = d.quantities.TheoremApplies();
  std::string checks_text;
  if (d.checks) {
    checks_text = fmt::format("checks: {}", CountsText(CountVerdicts(*d.checks)));
  } else {
    checks_text = "no checks run: " + d.checks_skipped;
  }
  switch (ExitCodeOf(d)) {
    case kExitCheckFailed:
      return fmt::format("CHECK FAILED: at least one claim was refuted ({}){}", checks_text,
                         applies ? "" : "; the theorem does not apply to this plant either (" +
                                            FailingAssumptionsSentence(d) + ")");
    case kExitNotApplicable:
      return fmt::format("NOT CERTIFIED: the theorem does not apply to this plant: {} ({})",
                         FailingAssumptionsSentence(d), checks_text);
    default:
    {
      const bounds::Quantities& q = d.quantities;
      std::string caveat;
      if (q.bmsb_source == "given" && !(q.bmsb_at_given && q.bmsb_at_given->covers_given)) {
        caveat = "; assump:bmsb rests on constants given by hand that boundcheck does not prove "
                 "(section 3.1)";
      }
      return fmt::format("CERTIFIED: every assumption of theorem:simplified-bound-v3 holds and no "
                         "check failed ({}){}",
                         checks_text, caveat);
    }
  }
}

std::string CanonicalCommand(const CertifyData& d) {
  std::vector<std::string> w = {"boundcheck", "certify", "plant.toml"};
  w.push_back(fmt::format("--trials {}", d.problem.simulation.trials));
  w.push_back(fmt::format("--horizon {}", d.problem.simulation.horizon));
  w.push_back(fmt::format("--seed {}", d.problem.simulation.seed));
  if (d.options.uncontrolled) w.push_back("--uncontrolled");
  if (d.options.no_checks) w.push_back("--no-checks");
  if (!d.options.no_checks && !d.options.uncontrolled) {
    w.push_back("--scale " + fmt::format("{:g}", d.options.scale));
    w.push_back("--alpha " + fmt::format("{:g}", d.options.alpha));
    if (!d.options.claims.empty()) w.push_back("--claims " + ShellWord(Join(d.options.claims, ",")));
    for (const std::string& p : d.options.perturb) w.push_back("--perturb " + ShellWord(p));
  }
  return Join(w, " ");
}

// ---------------------------------------------------------------------------
// Figures
// ---------------------------------------------------------------------------

std::vector<FigureOutcome> DrawReportFigures(const CertifyData& d, const fs::path& folder) {
  std::vector<FigureOutcome> out;
  const auto draw = [&](const std::string& name, const Figure& fig, const std::string& skip) {
    FigureOutcome o;
    o.name = name;
    o.title = fig.title;
    if (!skip.empty()) {
      o.skipped = true;
      o.error = skip;
    } else {
      const FigureResult r = DrawSvg(fig, (folder / (name + ".svg")).string());
      o.ok = r.ok;
      o.error = r.error;
    }
    out.push_back(o);
  };
  const double delta = d.problem.delta;
  const std::string qlabel = fmt::format("{:g}", 1.0 - delta);
  const SimulationSummary* s = d.simulation ? &*d.simulation : nullptr;

  // (1) theorem bound vs |Xbar_tau|.
  {
    Figure f;
    f.title = fmt::format("{}: bound on |X̄_τ| (theorem:stability-bound-all-epsilon) vs simulation",
                          d.problem.name);
    f.xlabel = "τ (sub-sampled time; τ = 0 drawn at τ = 1)";
    f.ylabel = "|X̄_τ|";
    f.log_x = f.log_y = true;
    if (!d.theorem_bound.x.empty()) {
      f.series.push_back({"bound (holds w.p. ≥ 1-δ at each τ)", d.theorem_bound.x, d.theorem_bound.y,
                          "lines", 1, 7});
      if (d.quantities.bound_limit) {
        f.series.push_back({"limit ln(2/δ) + ln N_3",
                            {d.theorem_bound.x.front(), d.theorem_bound.x.back()},
                            {*d.quantities.bound_limit, *d.quantities.bound_limit}, "lines", 3, 8});
      }
      if (d.quantities.tau0_prime_approx) {
        const double t0 = *d.quantities.tau0_prime_approx;
        f.series.push_back({"τ_0'(ε, δ/2, x_0)", {t0, t0},
                            {*std::min_element(d.theorem_bound.y.begin(), d.theorem_bound.y.end()),
                             d.theorem_bound.y.front()},
                            "lines", 5, 5});
      }
    }
    std::string skip;
    if (d.options.uncontrolled) {
      skip = "an uncontrolled run (U_t = 0): the bound is about Algorithm 1";
    } else if (s) {
      f.series.push_back({"median", s->tau, s->subsampled_median, "lines", 1, 1});
      f.series.push_back({"90th percentile", s->tau, s->subsampled_p90, "lines", 2, 2});
      f.series.push_back({qlabel + "-quantile (1-δ)", s->tau, s->subsampled_q, "lines", 4, 3});
    }
    draw("fig-subsampled-state", f, skip);
  }
  // (2) e(T) vs the estimation error.
  {
    Figure f;
    f.title = fmt::format("{}: estimation error bound e(T, δ, x_0) (def:e) vs simulation",
                          d.problem.name);
    f.xlabel = "T";
    f.ylabel = "‖θ̂_T − θ_*‖";
    f.log_x = f.log_y = true;
    if (!d.estimation_bound.x.empty()) {
      f.series.push_back({"e(T, δ, x_0) (claimed for T ≥ T_0)", d.estimation_bound.x,
                          d.estimation_bound.y, "lines", 1, 7});
    }
    if (d.quantities.T0 && !d.estimation_bound.y.empty()) {
      const auto [lo, hi] = std::minmax_element(d.estimation_bound.y.begin(), d.estimation_bound.y.end());
      double ymin = *lo;
      if (s) {
        for (double v : s->estimation_q) {
          if (std::isfinite(v) && v > 0) ymin = std::min(ymin, v);
        }
      }
      const double T0 = static_cast<double>(*d.quantities.T0);
      f.series.push_back({"T_0(δ, x_0)", {T0, T0}, {ymin, *hi}, "lines", 3, 8});
    }
    std::string skip;
    if (d.options.uncontrolled) {
      skip = "an uncontrolled run (U_t = 0): the bound is about Algorithm 1";
    } else if (s) {
      f.series.push_back({qlabel + "-quantile (1-δ) of ‖θ̂_T − θ_*‖", s->estimation_t,
                          s->estimation_q, "lines", 1, 3});
    }
    draw("fig-estimation-error", f, skip);
  }
  // (3) |X_t|, as in sec:sim.
  {
    Figure f;
    f.title = fmt::format("{}: |X_t| over {} trials ({})", d.problem.name,
                          d.problem.simulation.trials,
                          d.options.uncontrolled ? "uncontrolled, U_t = 0" : "Algorithm 1");
    f.xlabel = "t";
    f.ylabel = "|X_t|";
    if (s) {
      f.series.push_back({"median", s->t, s->state_median, "lines", 1, 1});
      f.series.push_back({"90th percentile", s->t, s->state_p90, "lines", 2, 2});
    }
    draw("fig-state-norm", f, s ? "" : "no simulation");
  }
  return out;
}

// ---------------------------------------------------------------------------
// results.json
// ---------------------------------------------------------------------------

nlohmann::json ResultsJson(const CertifyData& d, const std::vector<FigureOutcome>& figures) {
  const Problem& p = d.problem;
  nlohmann::json j;
  j["format"] = "boundcheck-certify/1";
  j["version"] = BOUNDCHECK_VERSION;
  j["plant"] = {{"name", p.name},
                {"n", p.n()},
                {"m", p.m()},
                {"kappa", p.kappa},
                {"kappa_given", p.kappa_given},
                {"A", bounds::MatrixToJson(p.A)},
                {"B", bounds::MatrixToJson(p.B)},
                {"x0", JsonArray(std::vector<double>(p.x0.data(), p.x0.data() + p.x0.size()))},
                {"disturbance_law", ToString(p.w_law)},
                {"Sigma_W", bounds::MatrixToJson(p.Sigma_W)},
                {"u_max", p.u_max},
                {"C", p.C},
                {"D", p.D()},
                {"excitation_law", ToString(p.v_law)},
                {"A0", bounds::MatrixToJson(p.A0)},
                {"B0", bounds::MatrixToJson(p.B0)},
                {"delta", p.delta}};
  j["settings"] = {{"mode", d.options.uncontrolled ? "uncontrolled" : "algorithm1"},
                   {"trials", p.simulation.trials},
                   {"horizon", p.simulation.horizon},
                   {"seed", p.simulation.seed},
                   {"scale", d.options.scale},
                   {"alpha", d.options.alpha},
                   {"claims", d.options.claims},
                   {"perturb", d.options.perturb},
                   {"no_checks", d.options.no_checks},
                   {"command", CanonicalCommand(d)}};
  std::vector<std::string> failing;
  for (const auto* a : FailingAssumptions(d.quantities)) failing.push_back(a->id);
  j["status"] = {{"exit_code", ExitCodeOf(d)},
                 {"verdict", VerdictLine(d)},
                 {"theorem_applies", d.quantities.TheoremApplies()},
                 {"failing_assumptions", failing}};
  j["bounds"] = bounds::ToJson(d.quantities, p);
  if (d.simulation) {
    const SimulationSummary& s = *d.simulation;
    j["simulation"] = {
        {"mode", sim::ToString(s.result.mode)},
        {"trials", s.result.trials},
        {"horizon", s.result.horizon},
        {"seed", s.result.seed},
        {"kernel", s.result.kernel},
        {"disturbance_law", s.result.disturbance_law},
        {"quantile_definition", sim::ToString(sim::QuantileDefinition::kInverseEcdf)},
        {"max_control_norm", s.max_control_norm},
        {"state_norm", {{"t", JsonArray(s.t)}, {"median", JsonArray(s.state_median)}, {"p90", JsonArray(s.state_p90)}}},
        {"subsampled_norm",
         {{"tau", JsonArray(s.tau)},
          {"median", JsonArray(s.subsampled_median)},
          {"p90", JsonArray(s.subsampled_p90)},
          {"quantile_1_minus_delta", JsonArray(s.subsampled_q)}}},
        {"estimation_error",
         {{"t", JsonArray(s.estimation_t)}, {"quantile_1_minus_delta", JsonArray(s.estimation_q)}}}};
  } else {
    j["simulation"] = nullptr;
  }
  j["theorem_bound_curve"] = d.theorem_bound.x.empty()
                                 ? nlohmann::json()
                                 : nlohmann::json{{"tau", JsonArray(d.theorem_bound.x)},
                                                  {"bound", JsonArray(d.theorem_bound.y)},
                                                  {"note", "the first point is tau = 0, drawn at tau = 1"}};
  j["estimation_bound_curve"] =
      d.estimation_bound.x.empty()
          ? nlohmann::json{{"missing", d.estimation_bound_missing}}
          : nlohmann::json{{"T", JsonArray(d.estimation_bound.x)}, {"e", JsonArray(d.estimation_bound.y)}};
  if (d.checks) {
    j["checks"] = checks::ReportToJson(d.checks->results, d.checks->familywise);
  } else {
    j["checks"] = {{"skipped", d.checks_skipped}};
  }
  j["figures"] = nlohmann::json::array();
  for (const FigureOutcome& f : figures) {
    j["figures"].push_back({{"name", f.name},
                            {"file", f.name + ".svg"},
                            {"title", f.title},
                            {"ok", f.ok},
                            {"skipped", f.skipped},
                            {"error", f.error}});
  }
  if (d.options.deterministic) {
    j["run"] = nullptr;
  } else {
    j["run"] = {{"command_line", d.options.command_line},
                {"git_commit", d.run.git_commit},
                {"machine", d.run.machine},
                {"nproc", d.run.nproc},
                {"threads", d.run.threads},
                {"seconds",
                 {{"bounds", d.run.seconds_bounds},
                  {"simulation", d.run.seconds_simulation},
                  {"checks", d.run.seconds_checks},
                  {"total", d.run.seconds_total}}}};
  }
  return RoundNumbers(j);
}

// ---------------------------------------------------------------------------
// report.md
// ---------------------------------------------------------------------------

namespace {

// tau_0' as the report prints it: exact when it fits in 64 bits, else ~double.
std::string Tau0Text(const bounds::Quantities& q) {
  if (q.tau0_prime) return fmt::format("{}", *q.tau0_prime);
  if (q.tau0_prime_approx) return "~" + FormatNumber(*q.tau0_prime_approx);
  if (q.tau0_prime_outside_approx) {
    return fmt::format("— (no theorem ε); at ε = m_q/2 = {}: {}", FormatNumber(*q.tau0_prime_outside_eps),
                       q.tau0_prime_outside ? fmt::format("{}", *q.tau0_prime_outside)
                                            : "~" + FormatNumber(*q.tau0_prime_outside_approx));
  }
  return "—";
}

// Section 3.1: the BMSB certificate (docs/bmsb-certificate.md) — the one the plant
// uses (certify = true) or, for hand-given constants, what boundcheck can prove
// beside them: the certificate at the given (k, Gamma_sb) and the certified
// alternative with the T_0, tau_0' that follow from it.
void RenderBmsbCertificate(const bounds::Quantities& q, const std::function<void(const std::string&)>& line) {
  const bounds::Quantities* used = q.bmsb_selection ? &q : q.bmsb_certified.get();
  line("### 3.1 BMSB certificate (assump:bmsb)");
  line("");
  if (used == nullptr || !used->bmsb_selection) {
    line(q.bmsb_certificate_refused.empty()
             ? "No certificate: the plant gives no BMSB constants and does not ask for one."
             : "No certificate for this plant: " + Cell(q.bmsb_certificate_refused) + ".");
    line("");
    return;
  }
  const bounds::BmsbSelection& s = *used->bmsb_selection;
  const bounds::BmsbCertificate& c = s.certificate;
  if (q.bmsb_source == "certified") {
    line("The constants the plant uses are **certified** (`[bmsb] certify = true`): p is a "
         "rigorous lower bound of the infimum over directions ζ of the block small-ball "
         "probability of Z_t (docs/bmsb-certificate.md).");
  } else {
    line("The constants the plant uses are **given by hand** (not used below for anything but "
         "the comparison). boundcheck proves what it can for this plant with the certificate "
         "(docs/bmsb-certificate.md): first at the given (k, Γ_sb), then with (k, γ_x, γ_u) "
         "chosen by the certificate itself (the *certified alternative*, what `[bmsb] certify = "
         "true` would use).");
    line("");
    if (q.bmsb_at_given) {
      const bounds::BmsbCertificate& g = q.bmsb_at_given->certificate;
      line(fmt::format(
          "- At the given k = {} and {}: certified p ≥ {}; the given p = {} is **{}**.", g.k,
          q.bmsb_at_given->exact_form
              ? fmt::format("Γ_sb = diag({}² I_n, {}² I_m)", FormatNumber(g.gamma_x), FormatNumber(g.gamma_u))
              : fmt::format("Γ_sb' = {} I ≥ Γ_sb (the given Γ_sb is not of the form diag(γ_x² I_n, "
                            "γ_u² I_m); a certificate for Γ_sb' holds for Γ_sb)",
                            FormatNumber(g.gamma_x * g.gamma_x)),
          FormatNumber(g.p), FormatNumber(*q.bmsb_p),
          q.bmsb_at_given->covers_given ? "proven" : "not proven by the certificate"));
      if (!q.bmsb_at_given->covers_given) {
        line("  (The certificate is a sufficient condition: a p above it is not refuted by it; "
             "the empirical check assump:bmsb in section 5 tests the given constants.)");
      }
    }
  }
  line("");
  line("| certificate input / result | value |");
  line("| --- | --- |");
  line(fmt::format("| λ_min(Σ_W) (Gaussian W) | {} |", FormatNumber(c.lambda_min_Sigma_W)));
  line(fmt::format("| V: uniform on the ball of radius C in R^m | C = {}, m = {} |", FormatNumber(c.C), c.m));
  line(fmt::format("| D = u_max − C, κ | {}, {} |", FormatNumber(c.D), c.kappa));
  line(fmt::format("| form | shift factor f = {}, later terms with + b D: n_b = {} of k − 1 |",
                   FormatNumber(c.shift_factor), c.block_starts));
  line(fmt::format("| k, γ_x, γ_u | {}, {}, {} |", c.k, FormatNumber(c.gamma_x), FormatNumber(c.gamma_u)));
  line(fmt::format("| Γ_sb = diag(γ_x² I_n, γ_u² I_m) | {} |", FormatMatrix(*used->Gamma_sb)));
  line(fmt::format("| certified p ≤ p* ≤ p_upper | {} ≤ p* ≤ {} |", FormatNumber(c.p), FormatNumber(c.p_upper)));
  line(fmt::format("| minimising cell of b = \\|ζ_u\\| | [{}, {}] ({} cells, {}) |", FormatNumber(c.b_lo),
                   FormatNumber(c.b_hi), c.cells, c.converged ? "converged" : "NOT converged: p still valid"));
  line(fmt::format("| error given away in that cell (quadrature, rounding) | {} |", FormatNumber(c.error_accounted)));
  line(fmt::format("| optimisation (NLopt, bounds/bmsb_select.h) | minimise {} = {}{}; {} certificates evaluated |",
                   ToString(s.target), FormatNumber(s.target_value),
                   s.fallback_note.empty() ? "" : " (" + Cell(s.fallback_note) + ")", s.search.evaluations));
  line("");
  line("Best candidate for each k (the search):");
  line("");
  line(fmt::format("| k | γ_x | γ_u | p | {} |", ToString(s.target)));
  line("| --- | --- | --- | --- | --- |");
  for (const auto& row : s.search.per_k) {
    line(fmt::format("| {}{} | {} | {} | {} | {} |", row.k, row.k == c.k ? " (chosen)" : "",
                     FormatNumber(row.gamma_x), FormatNumber(row.gamma_u), FormatNumber(row.p),
                     FormatNumber(row.target_value)));
  }
  line("");
  if (q.bmsb_source == "given") {
    const bounds::Quantities& a = *used;
    line("What follows from each set of constants (everything else equal):");
    line("");
    line("| quantity | given constants (used in this report) | certified alternative |");
    line("| --- | --- | --- |");
    line(fmt::format("| k, p | {}, {} | {}, {} |", *q.bmsb_k, FormatNumber(*q.bmsb_p), *a.bmsb_k,
                     FormatNumber(*a.bmsb_p)));
    line(fmt::format("| λ_min(Γ_sb) | {} | {} |", FormatNumber(SymmetricEigenvalues(*q.Gamma_sb)(0)),
                     FormatNumber(SymmetricEigenvalues(*a.Gamma_sb)(0))));
    line(fmt::format("| proven by boundcheck | {} | yes |",
                     q.bmsb_at_given ? (q.bmsb_at_given->covers_given ? "yes" : "no") : "no"));
    line(fmt::format("| T_0(δ, x_0) (def:T_0) | {} | {} |", Opt(q.T0), Opt(a.T0)));
    line(fmt::format("| T_0(δ/2, x_0) (def:T_0) | {} | {} |", Opt(q.T0_half_delta), Opt(a.T0_half_delta)));
    line(fmt::format("| τ_0'(ε, δ/2, x_0) (def:tau_0') | {} | {} |", Tau0Text(q), Tau0Text(a)));
    line(fmt::format("| ln K(ε, δ/2, x_0) (theorem:stability-bound-all-epsilon) | {} | {} |", Opt(q.log_K),
                     Opt(a.log_K)));
    line(fmt::format("| bound at τ = 0 (eqn:cor-stability-bound-all-epsilon-main-bound) | {} | {} |",
                     Opt(q.bound_sup), Opt(a.bound_sup)));
    line("");
    line("The empirical check of the certified alternative is `assump:bmsb/certificate` in section 5.");
  } else {
    line(fmt::format("What follows from it: T_0(δ, x_0) = {}, T_0(δ/2, x_0) = {}, τ_0'(ε, δ/2, x_0) = {} "
                     "(section 3). The empirical check of the certificate is `assump:bmsb` in section 5.",
                     Opt(q.T0), Opt(q.T0_half_delta), Tau0Text(q)));
  }
  line("");
}

}  // namespace

std::string RenderMarkdown(const CertifyData& d, const std::vector<FigureOutcome>& figures) {
  const Problem& p = d.problem;
  const bounds::Quantities& q = d.quantities;
  std::string md;
  const auto line = [&md](const std::string& s = "") { md += s + "\n"; };
  const auto figure = [&](const std::string& name) {
    for (const FigureOutcome& f : figures) {
      if (f.name != name) continue;
      if (f.ok) {
        line(fmt::format("![{}]({}.svg)", f.title, f.name));
        line();
        line(fmt::format("Data: [`{0}.dat`]({0}.dat), script: [`{0}.gp`]({0}.gp).{1}", f.name,
                         f.error.empty() ? "" : " Note: " + f.error + "."));
      } else if (f.skipped) {
        line(fmt::format("*Figure `{}.svg` not drawn:* {}.", f.name, f.error));
      } else {
        line(fmt::format("**Figure `{}.svg` could not be made:** {}.", f.name, f.error));
      }
      line();
      return;
    }
    line(fmt::format("**Figure `{}.svg` was not drawn.**", name));
    line();
  };

  line(fmt::format("# boundcheck certificate: {}", p.name));
  line();
  line(fmt::format("**{}** (exit code {})", VerdictLine(d), ExitCodeOf(d)));
  line();
  line("Paper: *Stability Bounds for Learning-Based Adaptive Control of Discrete-Time "
       "Multi-Dimensional Stochastic Linear Systems with Input Constraints* (Siriya, Zhu, Nešić, "
       "Pu). Claims are cited by their LaTeX labels; the errata applied are listed in section 6. "
       "Generated by `boundcheck certify` (docs/report.md explains every section).");
  line();

  // 1. Plant and settings.
  line("## 1. Plant and settings");
  line();
  line("| item | value |");
  line("| --- | --- |");
  line(fmt::format("| n, m | {}, {} |", p.n(), p.m()));
  line(fmt::format("| A | {} |", FormatMatrix(p.A)));
  line(fmt::format("| B | {} |", FormatMatrix(p.B)));
  line(fmt::format("| x_0 (\\|x_0\\| = {}) | {} |", FormatNumber(p.x0.norm()), FormatVector(p.x0)));
  std::string w_law = ToString(p.w_law);
  if (p.w_law == DisturbanceLaw::kStudentT) w_law += fmt::format(" (dof {})", FormatNumber(p.w_dof));
  line(fmt::format("| W_t (assump:disturbance) | {}, Σ_W = {} |", w_law, FormatMatrix(p.Sigma_W)));
  line(fmt::format("| u_max, C, D = u_max − C | {}, {}, {} |", FormatNumber(p.u_max),
                   FormatNumber(p.C), FormatNumber(p.D())));
  line(fmt::format("| κ | {}{} |", p.kappa, p.kappa_given ? "" : " (defaulted: the controllability index)"));
  line(fmt::format("| V_t (assump:exciting-noise) | {} of radius C |", ToString(p.v_law)));
  line(fmt::format("| Ā_0, B̄_0 | {}, {} |", FormatMatrix(p.A0), FormatMatrix(p.B0)));
  if (q.bmsb_k && q.Gamma_sb && q.bmsb_p) {
    line(fmt::format("| BMSB (assump:bmsb) | k = {}, p = {}, Γ_sb = {} ({}) |", *q.bmsb_k,
                     FormatNumber(*q.bmsb_p), FormatMatrix(*q.Gamma_sb),
                     q.bmsb_source != "given"
                         ? q.bmsb_source + ", section 3.1"
                         : (q.bmsb_at_given && q.bmsb_at_given->covers_given
                                ? "given in the plant file; proven by the certificate, section 3.1"
                                : "given in the plant file, not proven; the certificate: section 3.1")));
  } else {
    line(fmt::format("| BMSB (assump:bmsb) | {} |", q.bmsb_source));
  }
  line(fmt::format("| δ, ε | {}, {}{} |", FormatNumber(p.delta), Opt(q.epsilon),
                   q.epsilon_defaulted ? " (defaulted: ε_max / 2)" : ""));
  const EstimProfile defaults;
  if (p.estim_profile.c_err != defaults.c_err || p.estim_profile.c_T != defaults.c_T ||
      p.estim_profile.c_p != defaults.c_p) {
    line(fmt::format("| constants of prop:estim-bound | c_err = {}, c_T = {}, c_p = {} (not the printed 90, 10, 10) |",
                     FormatNumber(p.estim_profile.c_err), FormatNumber(p.estim_profile.c_T),
                     FormatNumber(p.estim_profile.c_p)));
  }
  line();
  line("| setting | value |");
  line("| --- | --- |");
  line(fmt::format("| simulation | {}, {} trials, horizon T = {} (τ ≤ {}), seed {} |", ModeName(d),
                   p.simulation.trials, p.simulation.horizon, p.simulation.horizon / p.kappa,
                   p.simulation.seed));
  if (d.checks) {
    line(fmt::format("| checks | {} (size scale {}, α = {}) |",
                     d.options.claims.empty() ? "every registered check" : Join(d.options.claims, ", "),
                     FormatNumber(d.options.scale), FormatNumber(d.options.alpha)));
  } else {
    line(fmt::format("| checks | none: {} |", d.checks_skipped));
  }
  if (!d.options.perturb.empty()) {
    line(fmt::format("| negative controls (--perturb) | {} |", Join(d.options.perturb, ", ")));
  }
  line();

  // 2. Assumptions.
  line("## 2. Assumptions");
  line();
  line(fmt::format("The theorem (theorem:simplified-bound-v3, theorem:stability-bound-all-epsilon) "
                   "**{}** to this plant.",
                   q.TheoremApplies() ? "applies" : "does not apply"));
  line();
  line("| assumption | what | status | margin | the numbers behind it |");
  line("| --- | --- | --- | --- | --- |");
  for (const auto& a : q.assumptions) {
    line(fmt::format("| {} | {} | {} | {} | {} |", a.id, Cell(a.title),
                     a.holds ? "holds" : "**FAILS**", Opt(a.margin), Cell(a.detail)));
  }
  line();
  const auto failing = FailingAssumptions(q);
  if (!failing.empty()) {
    for (const auto* a : failing) {
      line(fmt::format("- **{} fails**{}. What would satisfy it: {}", a->id,
                       a->margin ? " (margin " + FormatNumber(*a->margin) + ")" : "",
                       WhatWouldSatisfy(*a, q, p)));
    }
    line();
    line("The bound curves below are then undefined or outside the theorem; the simulation "
         "and the checks still run and report what happened (a violation there is not a "
         "counterexample to the paper: checks say NOT-APPLICABLE).");
    line();
  }
  if (const auto* a3 = FindAssumption(q, "assump:large-sat-level"); a3 && a3->holds) {
    line(fmt::format("assump:large-sat-level holds with margin {} (D/‖R_*^†‖ = {} > M_V̄ + M_W̄ = {}).",
                     Opt(a3->margin), FormatNumber(p.D() / q.norm_R_pinv),
                     FormatNumber(q.M_Vbar + q.M_Wbar)));
    line();
  }

  // 3. Constants.
  line("## 3. Constants");
  line();
  line("Every quantity of `boundcheck bounds --json` (errata applied; \"—\" = undefined for this "
       "plant, see the notes).");
  line();
  line("| quantity | paper label | value |");
  line("| --- | --- | --- |");
  for (const bounds::QuantityDescriptor& d : bounds::QuantityDescriptors()) {
    line(fmt::format("| {} | {} | {} |", d.symbol, d.label,
                     Cell(JsonValueText(bounds::ToJson(d.value(q))))));
  }
  line();
  line("As printed in the paper (before errata E5, F2, F3), for comparison:");
  line();
  line("| quantity | corrected | printed |");
  line("| --- | --- | --- |");
  line(fmt::format("| L_1 | {} | {} |", Opt(q.L1), Opt(q.L1_printed)));
  line(fmt::format("| L_2 | {} | {} |", Opt(q.L2), Opt(q.L2_printed)));
  line(fmt::format("| N_1 | {} | {} |", Opt(q.N1), Opt(q.N1_printed)));
  line(fmt::format("| ln N_2(x_0) | {} | {} |", Opt(q.log_N2), Opt(q.log_N2_printed)));
  const auto yes_no = [](const std::optional<bool>& b) { return b ? (*b ? "holds" : "FAILS") : "—"; };
  line(fmt::format("| τ_0' ≤ L_2 + L_1 ln(2/δ) (lemma:bound-time-stable) | {} | {} |",
                   yes_no(q.lemma_bound_time_stable_holds), yes_no(q.lemma_bound_time_stable_printed_holds)));
  line();
  if (!q.notes.empty()) {
    line("Notes:");
    line();
    for (const std::string& n : q.notes) line("- " + n);
    line();
  }
  RenderBmsbCertificate(q, line);

  // 4. Bound curves.
  const SimulationSummary* s = d.simulation ? &*d.simulation : nullptr;
  line("## 4. Bound curves");
  line();
  line(fmt::format("Quantiles are across the {} simulated trials (exact order statistics: the "
                   "inverse empirical CDF, lib/sim/quantile.h); (1 − δ) = {}.",
                   p.simulation.trials, FormatNumber(1.0 - p.delta)));
  line();
  line("### 4.1 The stability bound on |X̄_τ|");
  line();
  line("theorem:stability-bound-all-epsilon: for each fixed τ ≥ 0, with probability at least "
       "1 − δ, |X̄_τ| < ln(2/δ) + ln(K(ε, δ/2, x_0) λ(ε)^τ + N_3) "
       "(eqn:cor-stability-bound-all-epsilon-main-bound; per τ, not uniformly in τ: ERRATA F14). "
       "Log axes: τ = 0 is drawn at τ = 1. The bound is drawn out to ~10³ τ_0', beyond the point "
       "where it reaches its limit.");
  line();
  figure("fig-subsampled-state");
  if (!d.theorem_bound.x.empty()) {
    line(fmt::format("- bound at τ = 0: {}; limit: {}; τ_0' = {}", Opt(q.bound_sup), Opt(q.bound_limit),
                     Tau0Text(q)));
    if (q.log_K && q.log_N3 && q.lambda) {
      const double tau_near = (*q.log_K - *q.log_N3 - std::log(std::exp(1.0) - 1.0)) / -std::log(*q.lambda);
      line(fmt::format("- the bound is within 1 of its limit for τ ≥ {} (= {} τ_0')", FormatNumber(tau_near),
                       q.tau0_prime_approx ? FormatNumber(tau_near / *q.tau0_prime_approx) : "—"));
    }
    if (s && !d.options.uncontrolled) {
      const Approach a = ClosestApproach(s->tau, s->subsampled_q, [&](double tau) {
        return bounds::TheoremBoundAt(q, p.delta, tau);
      });
      line(fmt::format("- simulated τ ≤ {}: the largest ratio of the (1 − δ)-quantile of |X̄_τ| to "
                       "the bound is {} (at τ = {}); the bound held there with a factor {} to spare",
                       p.simulation.horizon / p.kappa, FormatNumber(a.ratio), FormatNumber(a.at),
                       FormatNumber(1.0 / a.ratio)));
    }
  } else {
    line(fmt::format("The bound is undefined for this plant{}; the figure shows the simulation only.",
                     q.TheoremApplies() ? "" : " (" + FailingAssumptionsSentence(d) + ")"));
    line();
  }
  if (s && !d.options.uncontrolled) {
    const std::size_t last = s->tau.size() - 1;
    line(fmt::format("- |X̄_τ| at τ = {}: median {}, 90th percentile {}, (1 − δ)-quantile {}",
                     FormatNumber(s->tau[last]), FormatNumber(s->subsampled_median[last]),
                     FormatNumber(s->subsampled_p90[last]), FormatNumber(s->subsampled_q[last])));
  }
  line();

  line("### 4.2 The estimation error bound");
  line();
  line("prop:estim-bound-all-time: with probability at least 1 − δ, ‖θ̂_T − θ_*‖ ≤ e(T, δ, x_0) "
       "(def:e) for all T ≥ T_0(δ, x_0) (def:T_0). e is drawn for every T ≥ 1; the claim covers "
       "T ≥ T_0 only.");
  line();
  figure("fig-estimation-error");
  if (!d.estimation_bound.x.empty()) {
    line(fmt::format("- T_0(δ, x_0) = {}; e(T_0, δ, x_0) = {}", Opt(q.T0), Opt(q.e_at_T0)));
  } else {
    line("- e(T, δ, x_0) is undefined: " + d.estimation_bound_missing);
  }
  if (s && !s->estimation_t.empty() && !d.options.uncontrolled) {
    const std::size_t last = s->estimation_t.size() - 1;
    const double T_last = s->estimation_t[last];
    std::string e_text;
    for (std::size_t i = 0; i < d.estimation_bound.x.size(); ++i) {
      if (d.estimation_bound.x[i] == T_last) {
        e_text = fmt::format(", e(T, δ, x_0) = {}", FormatNumber(d.estimation_bound.y[i]));
      }
    }
    line(fmt::format("- at T = {}: (1 − δ)-quantile of ‖θ̂_T − θ_*‖ = {}{}", FormatNumber(T_last),
                     FormatNumber(s->estimation_q[last]), e_text));
    if (q.T0 && static_cast<double>(*q.T0) > static_cast<double>(p.simulation.horizon)) {
      line(fmt::format("- the simulated horizon T = {} ends before T_0 = {}: the proposition claims "
                       "nothing inside it (e is drawn for comparison)",
                       p.simulation.horizon, *q.T0));
    }
  }
  line();

  line("### 4.3 |X_t| (as in sec:sim)");
  line();
  line(fmt::format("The median and 90th percentile of |X_t| over {} trials, {} — the statistics of "
                   "the paper's fig:median-90-plots.",
                   p.simulation.trials, ModeName(d)));
  line();
  figure("fig-state-norm");
  if (s) {
    line("| t | median \\|X_t\\| | 90th percentile |");
    line("| --- | --- | --- |");
    for (std::size_t g = 0; g < s->t.size(); ++g) {
      const double t = s->t[g];
      const double l = t > 0 ? std::log10(t) : 0.0;
      const bool decade = t == 0 || std::abs(l - std::round(l)) < 1e-12;
      if (decade || g + 1 == s->t.size()) {
        line(fmt::format("| {} | {} | {} |", FormatNumber(t), FormatNumber(s->state_median[g]),
                         FormatNumber(s->state_p90[g])));
      }
    }
    line();
    line(fmt::format("The largest |U_t| over all trials and times was {} (u_max = {}).",
                     FormatNumber(s->max_control_norm), FormatNumber(p.u_max)));
    line();
  }

  // 5. Checks.
  line("## 5. Checks");
  line();
  if (!d.checks) {
    line("No checks were run: " + d.checks_skipped + ".");
    line();
  } else {
    const checks::RunReport& r = *d.checks;
    line(fmt::format("{} checks: {}. Family-wise control: {} over the {} statistical checks at level "
                     "α = {} ({} FAIL and {} PASS downgraded to INCONCLUSIVE; docs/checker.md).",
                     r.results.size(), CountsText(CountVerdicts(r)), r.familywise.method,
                     r.familywise.family_size, FormatNumber(r.familywise.alpha),
                     r.familywise.downgraded_fail, r.familywise.downgraded_pass));
    line();
    line("| claim | label | kind | verdict | bound | observed | N | k | interval | slack |");
    line("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    // Undefined entries (NaN: e.g. a NOT-APPLICABLE check has no bound) as "—".
    const auto num = [](double v) { return std::isnan(v) ? std::string("—") : FormatNumber(v); };
    for (const auto& c : r.results) {
      const std::string verdict = c.verdict == checks::Verdict::kFail
                                      ? "**FAIL**"
                                      : std::string(checks::ToString(c.verdict));
      line(fmt::format("| {} | {} | {} | {} | {}{} | {} | {} | {} | [{}, {}] | {} |", Cell(c.title),
                       c.claim, checks::ToString(c.kind), verdict, num(c.bound),
                       c.perturb_factor != 1.0 ? fmt::format(" (×{})", FormatNumber(c.perturb_factor)) : "",
                       num(c.observed), c.trials, c.violations, num(c.interval_lo),
                       num(c.interval_hi), num(c.slack)));
    }
    line();
    line("N: trials (or evaluated points), k: violations; interval: Clopper–Pearson bounds on the "
         "violation probability (probability claims), confidence bounds on the mean (expectation "
         "claims) or [observed, observed] (deterministic claims); slack = bound / observed.");
    line();
    bool any_notes = false;
    for (const auto& c : r.results) {
      std::vector<std::string> parts;
      std::istringstream notes(c.notes);
      for (std::string n; std::getline(notes, n);) {
        if (!n.empty()) parts.push_back(n);
      }
      if (!c.familywise.empty()) parts.push_back(c.familywise);
      if (!c.violation_trials.empty()) {
        std::vector<std::string> idx;
        for (std::size_t i = 0; i < std::min<std::size_t>(10, c.violation_trials.size()); ++i) {
          idx.push_back(fmt::format("{}", c.violation_trials[i]));
        }
        parts.push_back(fmt::format("{} violations; the first violating trials/points: {}", c.violations,
                                    Join(idx, ", ")));
      }
      if (c.violating_point) {
        parts.push_back(fmt::format("violating point {} ({})", FormatVector(*c.violating_point),
                                    c.violating_point_note));
      }
      if (parts.empty()) continue;
      if (!any_notes) {
        line("Details:");
        line();
        any_notes = true;
      }
      line(fmt::format("- `{}`", c.claim));
      for (const std::string& part : parts) line("  - " + part);
    }
    if (any_notes) line();
  }

  // 6. Errata.
  line("## 6. Errata applied");
  line();
  line("From ../shared/paper/ERRATA.md; every number above uses the corrected forms.");
  line();
  for (const auto& e : q.errata) line(fmt::format("- **{}** {}", e.id, e.summary));
  line();

  // 7. Reproducibility.
  line("## 7. Reproducibility");
  line();
  line(fmt::format("- boundcheck version: {}", BOUNDCHECK_VERSION));
  line(fmt::format("- seed: {} (every number depends only on the plant file, the seed and the "
                   "settings; not on --threads)",
                   p.simulation.seed));
  line(fmt::format("- to reproduce, in this folder: `{}`", CanonicalCommand(d)));
  if (s) line(fmt::format("- simulation kernel: {}", s->result.kernel));
  line("- files: `report.md`, `results.json` (every number of this report), `plant.toml` (the "
       "plant file as used), and per figure `.svg`, `.dat`, `.gp`");
  line();
  line(kRunSectionBegin);
  line("## 8. This run (varies between runs)");
  line();
  if (d.options.deterministic) {
    line("Omitted (--deterministic): the command line as typed, git commit, machine, threads and "
         "run time are not recorded, so that regenerating this report changes it only where "
         "results change.");
  } else {
    line(fmt::format("- command line: `{}`", d.options.command_line));
    line(fmt::format("- git commit: {}", d.run.git_commit));
    line(fmt::format("- machine: {}, {} hardware threads; {} threads used", d.run.machine,
                     d.run.nproc, d.run.threads));
    line(fmt::format("- run time: {:.2f} s (bounds {:.2f} s, simulation {:.2f} s, checks {:.2f} s)",
                     d.run.seconds_total, d.run.seconds_bounds, d.run.seconds_simulation,
                     d.run.seconds_checks));
  }
  line(kRunSectionEnd);
  return md;
}

std::vector<FigureOutcome> WriteReportFiles(const CertifyData& d, const fs::path& folder) {
  std::vector<FigureOutcome> figures = DrawReportFigures(d, folder);
  WriteTextFile(folder / "plant.toml", d.plant_text);
  WriteTextFile(folder / "results.json", ResultsJson(d, figures).dump(1) + "\n");
  WriteTextFile(folder / "report.md", RenderMarkdown(d, figures));
  return figures;
}

}  // namespace boundcheck::report
