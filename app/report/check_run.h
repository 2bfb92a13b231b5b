#pragma once
// The options of a run of the checks, and the run: one definition each, shared by
// `boundcheck check`, `boundcheck certify` (and their merges) and the Python module's
// check() and certify().
//
//   CheckOptions     the six shared options (--claims, --alpha, --perturb, --scale,
//                    --threads, --seed) with their defaults;
//   k...Option       each one's command-line name, Python keyword and help: the command
//                    line reads them through cli::AddCheckOptions (app/cli/options.h),
//                    the Python module by keyword, and both print this help;
//   ClaimList        the one reading of a list of claims;
//   Write/ReadCheckOptions  the options as a shard file records them;
//   CheckContextOf   the one validation of the options (before any work), whose rules
//                    live in their floors: RequireThreadCount (lib/parallel.h),
//                    RequireSizeScale and RequireAlpha (checks/check.h),
//                    ParsePerturbations and RequireRegisteredCheck (checks/registry.h);
//   RunChecksInTurn  the checks one at a time, then the family-wise control.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "checks/check.h"
#include "checks/registry.h"

namespace boundcheck::report {

inline constexpr std::int64_t kMaxBatchSize = 1'000'000'000;

struct CheckOptions {
  std::vector<std::string> claims;    // labels to check (empty: every registered check)
  double alpha = 0.05;                // per-check and family-wise level, in (0, 0.5)
  std::vector<std::string> perturb;   // "LABEL=FACTOR", as given (checks::ParsePerturbation)
  double scale = 1.0;                 // check sizes (checks::CheckContext::size_scale)
  int threads = 0;                    // 0: all cores (never changes a result)
  std::optional<std::uint64_t> seed;  // default [simulation] seed
  std::string stopping = "anytime";   // checks::Stopping: "anytime" | "fixed"
  std::int64_t batch_size = checks::kDefaultBatchSize;  // trials per batch (anytime)
};

// One shared option: what the user types and reads.
struct OptionText {
  std::string_view flag;     // on the command line ("--alpha")
  std::string_view keyword;  // the Python module's keyword ("alpha")
  std::string_view help;     // `--help` and the Python docstrings
};

inline constexpr OptionText kClaimsOption{
    "--claims", "claims",
    "only these claims (the paper's labels), comma-separated (default: every registered check)"};
inline constexpr OptionText kAlphaOption{"--alpha", "alpha",
                                         "per-check and family-wise error level, in (0, 0.5)"};
inline constexpr OptionText kPerturbOption{
    "--perturb", "perturb",
    "LABEL=FACTOR: multiply that claim's bound by FACTOR (negative control); repeatable"};
inline constexpr OptionText kScaleOption{
    "--scale", "scale", "multiplies the checks' trial counts and search budgets, in (0, 1000]"};
inline constexpr OptionText kThreadsOption{
    "--threads", "threads", "worker threads (0: all cores; results do not depend on it)"};
inline constexpr OptionText kStoppingOption{
    "--stopping", "stopping",
    "anytime: each probability claim stops at the first batch where its verdict is decided "
    "(anytime-valid e-processes; --trials/--scale give the budget); fixed: one look at the "
    "budget"};
inline constexpr OptionText kBatchSizeOption{
    "--batch-size", "batch_size",
    "trials per batch of the anytime design, in [1, 1e9] (results do not depend on threads, "
    "shards or ranks)"};
inline constexpr OptionText kSeedOption{
    "--seed", "seed", "seed of every random choice (default: the plant's [simulation] seed)"};

// The options of the checks that a shard run records and its merge re-runs with, as keys
// "claims", "alpha", "perturb", "scale", "stopping", "batch_size" of `j` (app/cli/merge_command.cc checks their
// types when it reads a shard), and read back (a key that is absent keeps the default).
// The seed is each command's: check records the seed it used, certify the one given.
void WriteCheckOptions(const CheckOptions& options, nlohmann::json& j);
void ReadCheckOptions(const nlohmann::json& j, CheckOptions& options);

// How messages name an option: as typed on the command line, or as a Python keyword.
enum class OptionNames { kCommandLine, kPython };

// "COMMAND: --alpha" (or "COMMAND: alpha"): how a message names `option`.
std::string OptionWhere(std::string_view command, const OptionText& option, OptionNames names);

// The claims a run names, as every caller reads them: an empty list is refused (InputError
// "WHERE is an empty list, but must name at least one claim"; "none named" is spelled by not
// giving the option, or None), and a label named twice runs once (one row per claim).
// Whether each is registered is CheckContextOf's.
std::vector<std::string> ClaimList(const std::vector<std::string>& claims, const std::string& where);

// Validates `options` before any work, with messages led by "COMMAND: " and the option's
// name (`names`): every claim registered (checks::RequireRegisteredCheck), --perturb
// (checks::ParsePerturbations), --threads (RequireThreadCount), --scale
// (checks::RequireSizeScale), --alpha (checks::RequireAlpha), --stopping
// (checks::StoppingFromString), --batch-size (in [1, kMaxBatchSize]). Returns the
// context of the checks with alpha, size_scale, perturb, stopping, batch_size and threads
// (resolved: 0 is every
// hardware thread) set; the caller sets the plant, the seed, the split and the progress.
checks::CheckContext CheckContextOf(const CheckOptions& options, std::string_view command,
                                    OptionNames names = OptionNames::kCommandLine);

// What a caller does around each check of RunChecksInTurn (either may be empty): the
// command's progress lines, the Python module's Ctrl-C test (a throw stops the run).
struct CheckTurnHooks {
  std::function<void(std::size_t index, std::size_t count, const std::string& label)> before;
  std::function<void(const checks::CheckResult& result)> after;
};

// The checks `claims` names (empty: every registered check), in registry order, each by
// its own checks::RunChecks call (the hooks run between them), then the family-wise
// control over all of them. ApplyFamilywiseControl is idempotent, so the report equals
// the one call RunChecks(ctx, claims). The plant's quantities are computed once for all
// of them (CheckContext::quantities_once) unless ctx has them.
checks::RunReport RunChecksInTurn(checks::CheckContext ctx, const std::vector<std::string>& claims,
                                  const CheckTurnHooks& hooks = {});

}  // namespace boundcheck::report
