#pragma once
// The exact-merge data of a run split into parts (docs/cluster.md).
//
// Every Monte Carlo range of a command (the simulate run, each range of each
// check, certify's simulation) is identified by a key ("simulate",
// "prop:estim-bound#0", ...) and cut into N equal contiguous parts of
// [0, total). A Part holds one part of one range, in a form that merges
// exactly: the per-trial statistics (a sim::Result over [from, to): grid
// values, max |U_t|, first-violation times, so every order statistic, count
// and violating-trial list of the whole range is recomputed exactly), or the
// per-sample values of a sample range. A check that does not split (an
// adversarial search and its maximum, the BMSB test) is one kWhole part: its
// result, computed by one part.
//
// Shard files (`--shard K/N --save FILE.h5`) hold a RunHeader and Parts;
// `boundcheck merge` reads them and boundcheck-mpi exchanges the same Parts as
// in-memory HDF5 images (PartImage), merged by the same MergeParts.
//
// File layout: root attributes format = "boundcheck-shard", command, version, build,
// plant_name, plant (the plant file as used, byte for byte, or the built-in
// example's name), options (JSON text of every option that affects results),
// seed, shard_k, shard_n; group /parts with one group per Part ("0", "1", ...)
// with attributes key, kind, from, to, total and the data (result_h5.h layout
// for kSimulation; dataset "samples" [rows x width] for kSamples; attribute
// "result" (JSON text of checks::ToJson) for kWhole).

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "app/shard/hdf5_file.h"
#include "checks/check.h"
#include "lib/sim/simulator.h"

namespace boundcheck::shard {

// Limits of what a shard may declare (docs/cluster.md, "What merge checks").
// The number of shards N of a run.
inline constexpr int kMaxShards = 65536;
// The trials (or samples) of one range: the simulator's bound on a stream's
// steps (lib/sim/philox.h) caps trials x horizon far above this anyway.
inline constexpr std::int64_t kMaxRangeTotal = std::int64_t{1} << 40;
// The options (JSON text) of a shard and a check's stored result: 1 MiB.
inline constexpr std::size_t kMaxOptionsBytes = std::size_t{1} << 20;

struct ShardSpec {
  int k = 1, n = 1;  // the K-th (1-based) of N parts
};
// "K/N" with 1 <= K <= N <= kMaxShards; InputError ("--shard: '3/2' must be K/N with 1 <= K <= N").
ShardSpec ParseShard(const std::string& text);
// [total (K-1) / N, total K / N).
std::pair<std::int64_t, std::int64_t> PartRange(std::int64_t total, int k, int n);

// The vector instruction set this binary was compiled for ("avx512f fma",
// "avx2 fma", "sse2"): Eigen's reductions follow the vector width, so only
// shards of builds alike merge bit for bit (docs/cluster.md, mixed clusters).
std::string BuildIsa();

struct RunHeader {
  std::string command;  // "simulate" | "check" | "certify"
  std::string version = BOUNDCHECK_VERSION;
  std::string build = BuildIsa();  // the instruction set compiled for (see BuildIsa)
  std::string plant_name;
  std::string plant;    // the plant as used
  std::string options;  // JSON text
  std::uint64_t seed = 0;
  ShardSpec shard;
};

enum class PartKind { kSimulation, kSamples, kWhole };

struct Part {
  std::string key;
  PartKind kind = PartKind::kSimulation;
  std::int64_t from = 0, to = 0, total = 0;
  // The range [begin, end) of [0, total) that the parts of this key tile: the whole
  // [0, total) (end -1), or one batch of the anytime design (checks/sequential.h),
  // stored as the attributes range_from / range_to only then.
  std::int64_t begin = 0, end = -1;
  std::int64_t RangeEnd() const { return end < 0 ? total : end; }
  sim::Result result;           // kSimulation: trials [from, to)
  std::vector<double> samples;  // kSamples: rows [from, to), width values each
  int width = 0;
  std::string whole;  // kWhole: the CheckResult as JSON text
};

void WriteRunHeader(const H5Group& root, const RunHeader& header);
RunHeader ReadRunHeader(const H5Group& root);
// The group /parts (created by WriteRunHeader).
H5Group PartsGroup(const H5Group& root);
// Attributes key, kind, from, to, total (and range_from, range_to for a batch) of a
// part's group.
void WritePartAttributes(const H5Group& group, const Part& part);
void WritePart(const H5Group& parts, std::size_t index, const Part& part);
// Reads and validates one part completely (InputError naming the group and
// the attribute or dataset): its range, its data's types and shapes against
// its attributes, counts against trials, every stored check result.
// Non-finite simulation data are left to the run's own check (exit 3,
// sim::RequireFinite), as the unsharded run meets them.
Part ReadPart(const H5Group& group);
// The attributes key, kind, from, to, total (range_from, range_to) of a part's group,
// validated (0 <= range_from <= from <= to <= range_to <= total, range_from < range_to,
// 1 <= total <= kMaxRangeTotal); no data read.
Part ReadPartRange(const H5Group& group);
// The number P of parts in /parts, whose links must be exactly "0" .. "P-1".
std::size_t CountParts(const H5Group& parts);
// A split part (simulation, samples) of shard K/N holds part K of N of its range
// [begin, end): begin + PartRange(end - begin, K, N).
void RequirePartOfShard(const Part& part, ShardSpec spec, const std::string& where);
// The stored check result of a kWhole part, validated (claim of the key,
// 0 <= violations <= trials, violation_trials in [0, trials), p-values in [0, 1]).
checks::CheckResult WholeResultOf(const Part& part, const std::string& where);

struct ShardFile {
  std::string path;
  RunHeader header;
  std::vector<Part> parts;
};
void SaveShardFile(const std::string& path, const RunHeader& header,
                   const std::vector<Part>& parts);
// Header and parts (whole: for check and certify, whose parts are small), each
// validated (ReadPart), the parts named 0..P-1, each split part holding the
// range shard K/N must hold.
ShardFile LoadShardFile(const std::string& path);

// The shards of one run: equal headers but for shard.k, every K in 1..N
// exactly once. Throws InputError naming the file and what differs, the
// missing parts or the duplicated one.
void CheckShardSet(const std::vector<std::string>& paths, const std::vector<RunHeader>& headers);

// The parts of one key, in any order, tiling their range [begin, end) of [0, total)
// (empty parts allowed) -> one part over that range equal to the unsplit range. Throws InputError on
// gaps, overlaps or parts of different runs.
Part MergeParts(std::vector<Part> parts);

// A part as an in-memory HDF5 file image and back (boundcheck-mpi).
std::vector<char> PartImage(const Part& part);
Part PartFromImage(std::span<const char> image, const std::string& name);

}  // namespace boundcheck::shard
