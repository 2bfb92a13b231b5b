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
#include <optional>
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

// Limits of a simulation part as read from a file (docs/cluster.md, "What
// merge checks"): the state dimensions n, m (and kappa <= n); the values of one
// part read whole (ReadResult: the check and certify parts) -- 2^27 doubles, 1 GiB.
inline constexpr std::int64_t kMaxDimension = 4096;
inline constexpr std::int64_t kMaxPartValues = std::int64_t{1} << 27;

// The whole group as a Result (every array in memory), validated: attributes in
// range (n, m, kappa, trials, the range, horizon, grids increasing within the
// horizon, curves), every dataset of the shape its attributes give (and held
// in full by the file, hdf5_file.h), norms >= 0, first-violation times -1 or
// in [0, horizon]. NaN or inf values are left in: the run's finiteness check
// (sim::RequireFinite) meets them as the unsharded run would (exit 3).
sim::Result ReadResult(const H5Group& group);

// The first non-finite value of a part (earliest time, then lowest trial).
struct NonFinite {
  std::string quantity;
  std::int64_t trial = 0, t = 0;
  double value = 0.0;
};
// Throws sim::NonFiniteError (a NumericalError: exit 3) for it, as Simulate would.
[[noreturn]] void ThrowNonFinite(const NonFinite& first, const sim::Result& run);

// The attributes and grids of a group, and its columns one at a time.
class ResultColumns {
 public:
  // Reads the attributes and checks every dataset's type, shape and storage.
  explicit ResultColumns(const H5Group& group);
  // The Result without per-trial arrays (count() = rows of the group).
  const sim::Result& header() const { return header_; }
  std::vector<double> StateNorm(std::size_t g) const;
  std::vector<double> SubsampledNorm(std::size_t g) const;
  // Reads every value once, a column at a time: InputError for a value no run
  // writes (a negative norm, a first-violation time outside [-1, horizon]);
  // returns the first non-finite value, if any (the caller throws it with
  // ThrowNonFinite once every part has been checked).
  std::optional<NonFinite> CheckValues() const;

 private:
  sim::Result header_;
  std::string where_;
  H5Matrix state_, subsampled_, max_u_;
  std::optional<H5Matrix> estimation_, first_violation_;
};

}  // namespace boundcheck::shard
