// `boundcheck merge FILE.h5... [--json] [--out DIR]`: the shard files of one
// `simulate`, `check` or `certify` run (--shard K/N --save FILE.h5), in any
// order, into exactly what the unsplit command prints (and, for certify, the
// report folder it writes). Refuses (exit 2, naming the files and what
// differs) shards of different plants, options, seeds or versions, and
// missing or duplicated parts.
#include "app/cli/merge_command.h"

#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "app/cli/commands.h"
#include "app/cli/simulate_command.h"
#include "app/shard/result_h5.h"
#include "app/shard/shard_file.h"
#include "app/shard/simulate_run.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/sim/philox.h"

namespace boundcheck::cli {

namespace {

struct MergeArgs {
  std::vector<std::string> files;
  bool json = false;
  std::string out;
};

// An integer of a simulate shard's options, in [lo, hi].
std::int64_t OptionInt(const nlohmann::json& o, const char* key, std::int64_t lo, std::int64_t hi,
                       const std::string& file) {
  const nlohmann::json* v = o.contains(key) ? &o.at(key) : nullptr;
  if (v == nullptr || !v->is_number_integer() || v->get<std::int64_t>() < lo ||
      v->get<std::int64_t>() > hi) {
    throw InputError(fmt::format("{}: option '{}' is {}, but must be an integer in [{}, {}]", file,
                                 key, v ? PrintableText(v->dump(), 40) : "missing", lo, hi));
  }
  return v->get<std::int64_t>();
}

// What the run the simulate shards claim to be must have produced: from their
// (equal) options and plant.
shard::SimulateExpectation ExpectedSimulation(const shard::RunHeader& h, const Problem& problem,
                                              const std::string& file) {
  const nlohmann::json o = ShardOptions(h, "simulate");
  shard::SimulateExpectation e;
  e.trials = OptionInt(o, "trials", 1, shard::kMaxRangeTotal, file);
  e.horizon = OptionInt(o, "horizon", 1, sim::kMaxStreamSteps, file);
  const int ppd = static_cast<int>(OptionInt(o, "points_per_decade", 0, 1000, file));
  std::vector<std::int64_t> times;
  const nlohmann::json* t = o.contains("times") ? &o.at("times") : nullptr;
  if (t == nullptr || !t->is_array() || t->size() > static_cast<std::size_t>(shard::kMaxListLength)) {
    throw InputError(fmt::format("{}: option 'times' is {}, but must be a list of grid times",
                                 file, t ? PrintableText(t->dump(), 40) : "missing"));
  }
  for (const nlohmann::json& v : *t) {
    if (!v.is_number_integer()) {
      throw InputError(fmt::format("{}: option 'times' holds {}, but must hold integers", file,
                                   PrintableText(v.dump(), 40)));
    }
    times.push_back(v.get<std::int64_t>());
  }
  e.t_grid = sim::MakeGrid(e.horizon, ppd, times, "times");
  const nlohmann::json* mode = o.contains("mode") ? &o.at("mode") : nullptr;
  bool known = false;
  for (sim::Mode m :
       {sim::Mode::kAlgorithm1, sim::Mode::kUncontrolled, sim::Mode::kFrozenEstimate}) {
    if (mode != nullptr && mode->is_string() && mode->get<std::string>() == sim::ToString(m)) {
      e.mode = m;
      known = true;
    }
  }
  if (!known) {
    throw InputError(fmt::format("{}: option 'mode' is {}, but must be a simulation mode", file,
                                 mode ? PrintableText(mode->dump(), 40) : "missing"));
  }
  e.seed = h.seed;
  e.n = problem.n();
  e.m = problem.m();
  e.kappa = problem.kappa;
  return e;
}

// Simulate shards are merged one grid column at a time (they may be large),
// each validated completely first (shard::SimulateShards).
int MergeSimulate(const std::vector<std::string>& paths,
                  const std::vector<shard::RunHeader>& headers, bool json) {
  const Problem problem = SimulateProblemOf(headers.front());
  const shard::SimulateShards shards(
      paths, headers, ExpectedSimulation(headers.front(), problem, paths.front()));
  const shard::MergedSimulation merged = shards.Merge();
  if (merged.header.trials_from != 0 || merged.header.trials_to != merged.header.trials) {
    throw InputError(fmt::format("merge: the simulate shards hold trials [{}, {}), not all {}",
                                 merged.header.trials_from, merged.header.trials_to,
                                 merged.header.trials));
  }
  PrintSimulation(problem, merged.header, merged.quantiles, json);
  return kExitOk;
}

// The options the merge of `command` reads (check_command.cc, certify_command.cc,
// simulate_command.cc), of the types their writers give them: a forged type is
// bad input naming the file and the key, not a library exception (issue 26,
// class 10). Keys read with a default may be absent.
void ValidateShardOptions(const shard::RunHeader& h, const std::string& file) {
  const nlohmann::json o = ShardOptions(h, h.command);
  enum class T { kString, kBool, kNumber, kInteger, kUnsigned, kStrings, kIntegers };
  struct Key {
    const char* name;
    T type;
    bool required, null_ok;
  };
  const auto is = [](const nlohmann::json& v, T t) {
    const auto all = [&v](auto pred) {
      return v.is_array() && v.size() <= static_cast<std::size_t>(shard::kMaxListLength) &&
             std::all_of(v.begin(), v.end(), pred);
    };
    switch (t) {
      case T::kString:
        return v.is_string();
      case T::kBool:
        return v.is_boolean();
      case T::kNumber:
        return v.is_number();
      case T::kInteger:
        return v.is_number_integer();
      case T::kUnsigned:
        return v.is_number_unsigned() || (v.is_number_integer() && v.get<std::int64_t>() >= 0);
      case T::kStrings:
        return all([](const nlohmann::json& e) { return e.is_string(); });
      case T::kIntegers:
        return all([](const nlohmann::json& e) { return e.is_number_integer(); });
    }
    return false;
  };
  static const char* const kTypeText[] = {"a string",          "true or false",
                                          "a number",          "an integer",
                                          "an integer >= 0",   "a list of strings",
                                          "a list of integers"};
  std::vector<Key> keys = {{"source", T::kString, false, false},
                           {"overrides", T::kStrings, false, false}};
  if (h.command == "simulate") {
    keys.insert(keys.end(), {{"example", T::kString, false, false},
                             {"mode", T::kString, true, false},
                             {"trials", T::kInteger, true, false},
                             {"horizon", T::kInteger, true, false},
                             {"times", T::kIntegers, true, false},
                             {"points_per_decade", T::kInteger, true, false}});
  } else if (h.command == "check") {
    keys.insert(keys.end(), {{"claims", T::kStrings, false, false},
                             {"alpha", T::kNumber, false, false},
                             {"perturb", T::kStrings, false, false},
                             {"notes", T::kBool, false, false},
                             {"seed", T::kUnsigned, false, false},
                             {"scale", T::kNumber, false, false},
                             {"stopping", T::kString, false, false},
                             {"batch_size", T::kInteger, false, false}});
  } else if (h.command == "certify") {
    keys.insert(keys.end(), {{"out", T::kString, false, false},
                             {"html", T::kBool, false, false},
                             {"trials", T::kInteger, true, true},
                             {"horizon", T::kInteger, true, true},
                             {"seed", T::kUnsigned, true, true},
                             {"scale", T::kNumber, true, false},
                             {"alpha", T::kNumber, true, false},
                             {"claims", T::kStrings, true, false},
                             {"perturb", T::kStrings, true, false},
                             {"stopping", T::kString, false, false},
                             {"batch_size", T::kInteger, false, false},
                             {"no_checks", T::kBool, true, false},
                             {"uncontrolled", T::kBool, true, false},
                             {"deterministic", T::kBool, true, false}});
  }
  for (const Key& k : keys) {
    const bool present = o.contains(k.name);
    if (!present && !k.required) continue;
    const nlohmann::json* v = present ? &o.at(k.name) : nullptr;
    if (v != nullptr && ((k.null_ok && v->is_null()) || is(*v, k.type))) continue;
    throw InputError(fmt::format("{}: option '{}' of the shard is {}, but must be {}{}", file,
                                 k.name, v ? PrintableText(v->dump(), 60) : "missing",
                                 kTypeText[static_cast<int>(k.type)], k.null_ok ? " or null" : ""));
  }
}

int RunMerge(const MergeArgs& a) {
  if (a.files.empty()) throw InputError("merge: no shard files given");
  std::vector<shard::RunHeader> headers;
  for (const std::string& path : a.files) {
    const shard::H5File file = shard::H5File::OpenReadOnly(path);
    headers.push_back(shard::ReadRunHeader(file.Root()));
  }
  shard::CheckShardSet(a.files, headers);
  ValidateShardOptions(headers.front(), a.files.front());  // equal in every file
  const std::string& command = headers.front().command;
  if (command != "certify" && !a.out.empty()) {
    throw InputError(
        fmt::format("merge: --out is for certify shards; these are {} shards", command));
  }
  if (command == "simulate") return MergeSimulate(a.files, headers, a.json);
  std::vector<shard::ShardFile> files;
  for (const std::string& path : a.files) files.push_back(shard::LoadShardFile(path));
  if (command == "check") return MergeCheckShards(std::move(files), a.json);
  if (command == "certify") {
    if (a.json)
      throw InputError(
          "merge: --json is for simulate and check shards (certify writes results.json)");
    return MergeCertifyShards(std::move(files), a.out);
  }
  throw InputError(fmt::format("merge: {} holds shards of '{}', not of simulate, check or certify",
                               a.files.front(), command));
}

}  // namespace

void RegisterMerge(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "merge", "Merge the shard files of one simulate, check or certify run (--shard K/N --save)");
  static MergeArgs args;
  cmd->add_option("files", args.files, "the shard files (HDF5), any order")->required();
  cmd->add_flag("--json", args.json, "print one JSON object (simulate, check)");
  AddOutputPath(cmd, "--out", args.out,
                  "report folder (certify shards: required; never a folder named in a shard)");
  cmd->callback([&action]() { action = []() { return RunMerge(args); }; });
}

nlohmann::json ShardOptions(const shard::RunHeader& h, const std::string& command) {
  try {
    return nlohmann::json::parse(h.options);
  } catch (const nlohmann::json::exception&) {
    throw InputError("merge: the options of the " + command + " shards are not JSON");
  }
}

Problem ShardPlant(const shard::RunHeader& h, const nlohmann::json& options) {
  const std::string source = options.value("source", "");
  Problem p = ParsePlantToml(h.plant, source.empty() ? h.plant_name : source);
  p.source_path = source;
  p.overrides = options.value("overrides", std::vector<std::string>{});
  return p;
}

}  // namespace boundcheck::cli
