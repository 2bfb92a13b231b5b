#pragma once
// `boundcheck merge FILE.h5... [--json] [--out DIR]` (merge_command.cc) and
// the per-command halves it calls: each re-runs its command's output path on
// the merged parts (app/shard/trial_split_impl.h: MergeSplit), so a merge
// prints what the unsplit command prints.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/shard/shard_file.h"
#include "lib/problem.h"

namespace boundcheck::cli {

// check_command.cc: the check table (or JSON) of the shards' run; its exit code.
int MergeCheckShards(std::vector<shard::ShardFile> files, bool json);
// certify_command.cc: the report folder of the shards' run into `out` (required:
// the folder recorded in a shard is never written; InputError when empty); its
// exit code.
int MergeCertifyShards(std::vector<shard::ShardFile> files, const std::string& out);

// The options the shards' `command` run recorded (RunHeader::options), as JSON;
// InputError "merge: the options of the COMMAND shards are not JSON" otherwise.
nlohmann::json ShardOptions(const shard::RunHeader& h, const std::string& command);
// The plant as the shards' run used it: the stored text (--set already applied),
// with the run's `source` path and `overrides` from its options.
Problem ShardPlant(const shard::RunHeader& h, const nlohmann::json& options);

}  // namespace boundcheck::cli
