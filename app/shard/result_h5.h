#pragma once
// The per-trial data of a sim::Result in an HDF5 group: the layout of
// `simulate --dump FILE.h5` (at the file's root) and of every simulation part
// of a shard file (docs/cluster.md).
//
//   t                      int64 [times]              the t-grid
//   tau                    int64 [block times]        the tau-grid
//   state_norm             double [trials x times]    |X_t|
//   subsampled_state_norm  double [trials x taus]     |Xbar_tau| = |X_{kappa tau}|
//   estimation_error       double [trials x times]    ||thetahat_t - theta_*|| (NaN at t = 0;
//                                                      absent when not recorded)
//   max_abs_u              double [trials]            max_{t < T} |U_t|
//   first_violation        int64 [trials x curves]    first violation time per bound curve
//                                                      (-1: none; absent without curves)
// Rows are trials trials_from .. trials_to - 1 of the run. Attributes:
// plant_name, mode, n, m, kappa, seed, trials, trials_from, trials_to (the
// trial range), horizon, disturbance_law, outside_assumption_1, version,
// quantile_definition, kernel, threads, seconds, fallback_solves, and the
// curves (curve_names, curve_quantities as JSON text, curve_starts).
//
// Written in chunks of trials (ResultWriter::Append), never a whole array at
// once; read whole (ReadResult, for the small ranges of the checks) or one
// grid column at a time (ResultColumns, for merging large simulate shards).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "app/shard/hdf5_file.h"
#include "lib/sim/simulator.h"

namespace boundcheck::shard {

class ResultWriter {
 public:
  // `layout`: a Result of the run whose rows [from, to) this group will hold
  // (grids, flags, curves; its per-trial arrays are not read).
  ResultWriter(const H5Group& group, const sim::Result& layout, std::int64_t from, std::int64_t to);
  // The next rows: chunk.trials_from must equal the end of what was written.
  void Append(const sim::Result& chunk);
  // After the last chunk: the run's timing and diagnostics attributes.
  void Finish(int threads, double seconds, std::int64_t fallback_solves);
  std::int64_t written_to() const { return next_; }

 private:
  const H5Group& group_;
  std::int64_t from_, to_, next_;
  std::unique_ptr<H5Matrix> state_, subsampled_, estimation_, max_u_, first_violation_;
};

// The whole group as a Result (every array in memory).
sim::Result ReadResult(const H5Group& group);

// The attributes and grids of a group, and its columns one at a time.
class ResultColumns {
 public:
  explicit ResultColumns(const H5Group& group);
  // The Result without per-trial arrays (count() = rows of the group).
  const sim::Result& header() const { return header_; }
  std::vector<double> StateNorm(std::size_t g) const;
  std::vector<double> SubsampledNorm(std::size_t g) const;

 private:
  sim::Result header_;
  H5Matrix state_, subsampled_;
};

}  // namespace boundcheck::shard
