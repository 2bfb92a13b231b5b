#pragma once
// The output of `boundcheck simulate`, shared by `boundcheck merge` and
// boundcheck-mpi so that all three print the same thing.

#include <filesystem>

#include "app/shard/shard_file.h"
#include "app/shard/simulate_run.h"
#include "lib/problem.h"
#include "lib/sim/simulator.h"

namespace boundcheck::cli {

// The table (or with json, the JSON object) of a run: r gives the metadata,
// trial range and timing, q the quantiles of |X_t| on r.t_grid.
void PrintSimulation(const Problem& problem, const sim::Result& r, const shard::GridQuantiles& q,
                     bool json);

// The recognisers of the files a previous boundcheck run wrote (replaced
// without --force; app/report/output_file.h): an HDF5 shard file or dump, and
// a --trajectory CSV (its header line).
bool MadeByBoundcheckHdf5(const std::filesystem::path& path);
bool IsTrajectoryCsv(const std::filesystem::path& path);

// The problem a simulate shard file was run on (its plant text, or the
// built-in example it names).
Problem SimulateProblemOf(const shard::RunHeader& header);

}  // namespace boundcheck::cli
