#pragma once
// `boundcheck merge FILE.h5... [--json] [--out DIR]` (merge_command.cc) and
// the per-command halves it calls: each re-runs its command's output path on
// the merged parts (app/shard/trial_split_impl.h: MergeSplit), so a merge
// prints what the unsplit command prints.

#include <string>
#include <vector>

#include "app/shard/shard_file.h"

namespace boundcheck::cli {

// check_command.cc: the check table (or JSON) of the shards' run; its exit code.
int MergeCheckShards(std::vector<shard::ShardFile> files, bool json);
// certify_command.cc: the report folder of the shards' run into `out` ("":
// the folder the run would have used); its exit code.
int MergeCertifyShards(std::vector<shard::ShardFile> files, const std::string& out);

}  // namespace boundcheck::cli
