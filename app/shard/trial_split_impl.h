#pragma once
// The three ways a run's Monte Carlo ranges are split (checks/trial_split.h),
// all through the same Parts and MergeParts (app/shard/shard_file.h):
//   ShardSplit     `--shard K/N --save`: runs part K of every range and keeps it;
//   MergeSplit     `boundcheck merge`: runs nothing, serves every range merged
//                  from the shard files' parts;
//   ExchangeSplit  boundcheck-mpi: runs part rank + 1 of every range, exchanges
//                  the parts (as HDF5 images) with the other processes and
//                  returns the merged range.
// A range is identified by "key#i", its i-th call with that key in the run
// (every process makes the same calls in the same order: the checks are
// deterministic); a check that does not split is run whole by part
// (i mod N) + 1 of its i-th Whole call.

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "app/shard/shard_file.h"
#include "checks/trial_split.h"

namespace boundcheck::shard {

// How processes exchange bytes (boundcheck-mpi: MPI; tests: one process).
class Exchange {
 public:
  virtual ~Exchange() = default;
  virtual int rank() const = 0;  // 0-based
  virtual int size() const = 0;
  // Every process's bytes in rank order, on every process.
  virtual std::vector<std::vector<char>> AllGather(std::span<const char> mine) = 0;
  // On rank 0: every process's bytes in rank order; elsewhere: empty.
  virtual std::vector<std::vector<char>> Gather(std::span<const char> mine) = 0;
};

// The trials of the range [0, total) that part k of n runs; InputError when
// the part would be empty (fewer trials than parts).
std::pair<std::int64_t, std::int64_t> RequirePart(const std::string& key, std::int64_t total,
                                                  ShardSpec spec);

class SplitBase : public checks::TrialSplit {
 protected:
  std::string NextKey(const std::string& key) { return key + "#" + std::to_string(calls_[key]++); }
  std::string NextWholeKey(const std::string& label, int* index) {
    *index = wholes_++;
    return NextKey(label);
  }

 private:
  std::map<std::string, int> calls_;
  int wholes_ = 0;
};

class ShardSplit : public SplitBase {
 public:
  explicit ShardSplit(ShardSpec spec) : spec_(spec) {}
  sim::Result Simulate(const std::string& key, const Problem& problem,
                       const sim::Options& options) override;
  std::vector<double> Sample(const std::string& key, std::int64_t count, int width,
                             const checks::SampleFill& fill) override;
  checks::CheckResult Whole(const std::string& label,
                            const std::function<checks::CheckResult()>& run) override;
  // A shard sees only its part of each batch: it runs every batch, merge decides.
  bool Decides() const override { return false; }
  const std::vector<Part>& parts() const { return parts_; }

 private:
  ShardSpec spec_;
  std::vector<Part> parts_;
};

class MergeSplit : public SplitBase {
 public:
  // The shard files of one run (CheckShardSet already passed).
  explicit MergeSplit(std::vector<ShardFile> files);
  sim::Result Simulate(const std::string& key, const Problem& problem,
                       const sim::Options& options) override;
  std::vector<double> Sample(const std::string& key, std::int64_t count, int width,
                             const checks::SampleFill& fill) override;
  checks::CheckResult Whole(const std::string& label,
                            const std::function<checks::CheckResult()>& run) override;
  void Skip(const std::string& key, std::int64_t count) override;
  // InputError if a stored range was never asked for (files of another run).
  void RequireAllUsed() const;

 private:
  Part Take(const std::string& key, PartKind kind);
  std::map<std::string, std::vector<Part>> parts_;
};

class ExchangeSplit : public SplitBase {
 public:
  explicit ExchangeSplit(Exchange& exchange) : exchange_(exchange) {}
  sim::Result Simulate(const std::string& key, const Problem& problem,
                       const sim::Options& options) override;
  std::vector<double> Sample(const std::string& key, std::int64_t count, int width,
                             const checks::SampleFill& fill) override;
  checks::CheckResult Whole(const std::string& label,
                            const std::function<checks::CheckResult()>& run) override;

 private:
  Part Reduce(const Part& mine);
  ShardSpec spec() const { return {exchange_.rank() + 1, exchange_.size()}; }
  Exchange& exchange_;
};

}  // namespace boundcheck::shard
