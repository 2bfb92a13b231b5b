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

namespace boundcheck::cli {

namespace {

struct MergeArgs {
  std::vector<std::string> files;
  bool json = false;
  std::string out;
};

// Simulate shards are merged one grid column at a time (they may be large).
int MergeSimulate(const std::vector<std::string>& paths,
                  const std::vector<shard::RunHeader>& headers, bool json) {
  std::vector<shard::H5File> files;
  std::vector<shard::H5Group> groups;
  std::vector<std::unique_ptr<shard::ResultColumns>> parts;
  std::vector<const shard::ResultColumns*> views;
  for (const std::string& path : paths) {
    files.push_back(shard::H5File::OpenReadOnly(path));
    groups.push_back(shard::PartsGroup(files.back().Root()).OpenGroup("0"));
    parts.push_back(std::make_unique<shard::ResultColumns>(groups.back()));
    views.push_back(parts.back().get());
  }
  const shard::MergedSimulation merged = shard::MergeSimulationParts(views);
  if (merged.header.trials_from != 0 || merged.header.trials_to != merged.header.trials) {
    throw InputError(fmt::format("merge: the simulate shards hold trials [{}, {}), not all {}",
                                 merged.header.trials_from, merged.header.trials_to,
                                 merged.header.trials));
  }
  PrintSimulation(SimulateProblemOf(headers.front()), merged.header, merged.quantiles, json);
  return kExitOk;
}

int RunMerge(const MergeArgs& a) {
  if (a.files.empty()) throw InputError("merge: no shard files given");
  std::vector<shard::RunHeader> headers;
  for (const std::string& path : a.files) {
    const shard::H5File file = shard::H5File::OpenReadOnly(path);
    headers.push_back(shard::ReadRunHeader(file.Root()));
  }
  shard::CheckShardSet(a.files, headers);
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
  cmd->add_option("--out", args.out, "report folder (certify; default: the run's)");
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
