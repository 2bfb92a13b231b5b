// libFuzzer target over the shard reader and the merge's validation (issue 26:
// a shard file from another node, a crashed write or a forgery must never
// crash boundcheck; docs/cluster.md, "What merge checks").
//
// Raw HDF5 bytes would mostly fuzz libhdf5 (not ours, uninstrumented, known to
// crash on malformed files). Instead the input drives FuzzedDataProvider to
// forge what an attacker controls through a WELL-FORMED HDF5 file: starting
// from a valid shard (simulate or check, shard 1/2), attributes are replaced
// by others of any type, shape and value (strings where numbers are expected,
// arrays where scalars are, huge counts), datasets by others of any class,
// rank and declared size (chunked and never written: a 10^12-row dataset in a
// small file), single values by NaN, inf, negatives or huge numbers, and
// objects by soft links, external links, extra or missing groups. The file is
// written with the HDF5 C API to a temporary folder, then read as `merge`
// reads it: shard::LoadShardFile (every part validated), shard::MergeParts
// with the valid shard 2/2, sim::RequireFinite on merged simulations, and for
// simulate shards shard::SimulateShards (the column-at-a-time merge) and its
// Merge. InputError (exit 2) and NumericalError (exit 3) are the acceptable
// outcomes; a crash, a sanitizer report, a hang or any other exception (it
// escapes and terminates) is a finding.
//
// Sources it needs (keep it small: the shard reader and validation, not the
// app): app/shard/hdf5_file.cc, app/shard/shard_file.cc, app/shard/result_h5.cc,
// lib/untrusted_json.cc, app/shard/simulate_run.cc; checks/check.cc (the
// stored check results: CheckResultFromJson); lib/ (plant_file.cc for
// PrintableText, errors) and lib/sim/ (simulator.cc for MergeShards and
// MakeGrid, finite_check.cc, quantile.cc and what they use); HDF5 (serial C
// library), fmt, nlohmann-json.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <limits>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "app/shard/hdf5_file.h"
#include "app/shard/result_h5.h"
#include "app/shard/shard_file.h"
#include "app/shard/simulate_run.h"
#include "lib/errors.h"
#include "lib/sim/finite_check.h"

namespace {

namespace shard = boundcheck::shard;
namespace sim = boundcheck::sim;
using shard::H5Id;

constexpr std::int64_t kTrials = 12;
constexpr std::int64_t kHorizon = 100;

// A folder of this process for the forged files.
const std::string& Folder() {
  static const std::string folder = [] {
    char templ[] = "/tmp/shard_fuzzer.XXXXXX";
    const char* d = mkdtemp(templ);
    if (d == nullptr) abort();
    return std::string(d);
  }();
  return folder;
}

// A simulation of trials [from, to) of kTrials, of the shape a run writes.
sim::Result MakeSimulation(std::int64_t from, std::int64_t to, bool with_curve) {
  sim::Result r;
  r.problem_name = "fuzz";
  r.n = 2;
  r.m = 1;
  r.kappa = 2;
  r.seed = 3;
  r.trials = kTrials;
  r.trials_from = from;
  r.trials_to = to;
  r.horizon = kHorizon;
  r.disturbance_law = "gaussian";
  r.kernel = "general";
  r.t_grid = {0, 1, 2, 5, 10, 100};
  r.tau_grid = {0, 1, 5, 50};
  const auto count = static_cast<std::size_t>(to - from);
  for (std::size_t g = 0; g < r.t_grid.size(); ++g) {
    for (std::size_t i = 0; i < count; ++i) {
      r.state_norm.push_back(1.0 + 0.1 * static_cast<double>(g + i));
      r.estimation_error.push_back(g == 0 ? std::nan("") : 0.5 / static_cast<double>(g));
    }
  }
  for (std::size_t g = 0; g < r.tau_grid.size(); ++g) {
    for (std::size_t i = 0; i < count; ++i) r.subsampled_norm.push_back(1.0 + 0.2 * g);
  }
  r.max_control_norm.assign(count, 2.0);
  if (with_curve) {
    sim::ViolationRecord v;
    v.name = "bound";
    v.quantity = sim::BoundQuantity::kStateNorm;
    v.start = 1;
    for (std::size_t i = 0; i < count; ++i) {
      v.first_violation.push_back(i % 3 == 0 ? 7 : -1);
      if (i % 3 == 0) v.violating_trials.push_back(from + static_cast<std::int64_t>(i));
    }
    r.violations.push_back(v);
  }
  return r;
}

std::vector<shard::Part> MakeParts(bool simulate, int k) {
  const auto [from, to] = shard::PartRange(kTrials, k, 2);
  std::vector<shard::Part> parts;
  shard::Part p;
  p.key = simulate ? "simulate" : "prop:stability-random-varying-param#0";
  p.kind = shard::PartKind::kSimulation;
  p.from = from;
  p.to = to;
  p.total = kTrials;
  p.result = MakeSimulation(from, to, !simulate);
  parts.push_back(p);
  if (simulate) return parts;
  shard::Part s;
  s.key = "lemma:stability-deterministic-param#0";
  s.kind = shard::PartKind::kSamples;
  s.width = 3;
  s.total = 20;
  std::tie(s.from, s.to) = shard::PartRange(20, k, 2);
  for (std::int64_t i = s.from; i < s.to; ++i) {
    for (int c = 0; c < s.width; ++c) s.samples.push_back(0.25 * static_cast<double>(i + c));
  }
  parts.push_back(s);
  if (k == 1) {
    shard::Part w;
    w.key = "lemma:sat-func-bound#0";
    w.kind = shard::PartKind::kWhole;
    w.from = 0;
    w.to = w.total = 1;
    w.whole =
        R"({"claim":"lemma:sat-func-bound","verdict":"PASS","bound":4.16,"observed":4.16,)"
        R"("trials":580,"violations":0,"interval":[4.16,4.16],"slack":1,"violation_trials":[],)"
        R"("kind":"deterministic","applicable":true})";
    parts.push_back(w);
  }
  return parts;
}

shard::RunHeader MakeHeader(bool simulate, int k) {
  shard::RunHeader h;
  h.command = simulate ? "simulate" : "check";
  h.plant_name = "fuzz";
  h.plant = "name = \"fuzz\"\n";
  h.options = R"({"trials":12,"horizon":100,"mode":"algorithm1","times":[],"points_per_decade":0})";
  h.seed = 3;
  h.shard = {k, 2};
  return h;
}

// The valid shard 2/2 of each command, written once.
// The valid shard 2/2 of each kind, written once, and its bytes as written.
struct ValidShard {
  std::string path;
  std::string bytes;
};
std::map<bool, ValidShard>& SecondShards() {
  static std::map<bool, ValidShard> shards;
  return shards;
}

std::string ReadBytes(const std::string& path) {
  std::string bytes;
  if (FILE* f = std::fopen(path.c_str(), "rb")) {
    char buffer[65536];
    for (std::size_t got; (got = std::fread(buffer, 1, sizeof buffer, f)) > 0;) bytes.append(buffer, got);
    std::fclose(f);
  }
  return bytes;
}

const std::string& SecondShard(bool simulate) {
  auto& shards = SecondShards();
  auto it = shards.find(simulate);
  if (it == shards.end()) {
    const std::string path = Folder() + (simulate ? "/simulate2.h5" : "/check2.h5");
    shard::SaveShardFile(path, MakeHeader(simulate, 2), MakeParts(simulate, 2));
    it = shards.emplace(simulate, ValidShard{path, ReadBytes(path)}).first;
  }
  return it->second.path;
}

// A forged shard may hold an external link into a valid shard 2/2, and Forge opens the
// forged file read-write, so an edit through that link can change the valid shard on
// disk: every input starts from the valid shards as written, or a later input's
// unforged merge would fail on the previous input's forgery (a harness finding, not
// the reader's: the reader follows no link).
void RestoreSecondShards() {
  for (const auto& [simulate, shard] : SecondShards()) {
    if (ReadBytes(shard.path) == shard.bytes) continue;
    FILE* f = std::fopen(shard.path.c_str(), "wb");
    if (f == nullptr) abort();
    if (std::fwrite(shard.bytes.data(), 1, shard.bytes.size(), f) != shard.bytes.size()) abort();
    if (std::fclose(f) != 0) abort();
  }
}

// ---- forging through the HDF5 C API ----

const char* const kAttributeNames[] = {
    "format", "command", "version", "build", "plant_name", "plant", "options", "seed",
    "shard_k", "shard_n", "key", "kind", "from", "to", "total", "width", "result", "mode", "n",
    "m", "kappa", "trials", "trials_from", "trials_to", "horizon", "disturbance_law",
    "outside_assumption_1", "kernel", "threads", "seconds", "fallback_solves", "curve_names",
    "curve_quantities", "curve_starts"};
const char* const kDatasetNames[] = {"t", "tau", "state_norm", "subsampled_state_norm",
                                     "estimation_error", "max_abs_u", "first_violation",
                                     "samples"};

std::string Pick(FuzzedDataProvider& in, const char* const* names, std::size_t count) {
  if (in.ConsumeIntegralInRange(0, 15) == 0) return in.ConsumeRandomLengthString(12);
  return names[in.ConsumeIntegralInRange<std::size_t>(0, count - 1)];
}

// A group of the file: the root, /parts, or one of the parts.
H5Id PickGroup(FuzzedDataProvider& in, hid_t file) {
  const int which = in.ConsumeIntegralInRange(0, 5);
  std::string path = which == 0 ? "/" : which == 1 ? "/parts" : "/parts/" + std::to_string(which - 2);
  if (H5Lexists(file, "/parts", H5P_DEFAULT) <= 0 && which > 0) path = "/";
  if (which >= 2) {
    H5L_info_t info{};
    if (H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0 ||
        H5Lget_info(file, path.c_str(), &info, H5P_DEFAULT) < 0 || info.type != H5L_TYPE_HARD) {
      path = "/";
    }
  }
  H5Id g(H5Gopen2(file, path.c_str(), H5P_DEFAULT));
  if (!g.valid()) g = H5Id(H5Gopen2(file, "/", H5P_DEFAULT));
  return g;
}

double PickDouble(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 6)) {
    case 0:
      return std::nan("");
    case 1:
      return std::numeric_limits<double>::infinity();
    case 2:
      return -1.0;
    case 3:
      return 1e300;
    case 4:
      return -std::numeric_limits<double>::infinity();
    default:
      return in.ConsumeFloatingPoint<double>();
  }
}

std::int64_t PickInt(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 5)) {
    case 0:
      return -1;
    case 1:
      return std::numeric_limits<std::int64_t>::max();
    case 2:
      return std::int64_t{1} << in.ConsumeIntegralInRange(0, 62);
    case 3:
      return in.ConsumeIntegralInRange<std::int64_t>(-3, 30);
    default:
      return in.ConsumeIntegral<std::int64_t>();
  }
}

// A type: int64, uint64, int8, double, float, vlen string, fixed string, compound.
H5Id PickType(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 7)) {
    case 0:
      return H5Id(H5Tcopy(H5T_NATIVE_INT64));
    case 1:
      return H5Id(H5Tcopy(H5T_NATIVE_UINT64));
    case 2:
      return H5Id(H5Tcopy(H5T_NATIVE_INT8));
    case 3:
      return H5Id(H5Tcopy(H5T_NATIVE_DOUBLE));
    case 4:
      return H5Id(H5Tcopy(H5T_NATIVE_FLOAT));
    case 5: {
      H5Id t(H5Tcopy(H5T_C_S1));
      H5Tset_size(t.get(), H5T_VARIABLE);
      return t;
    }
    case 6: {
      H5Id t(H5Tcopy(H5T_C_S1));
      H5Tset_size(t.get(), in.ConsumeIntegralInRange<std::size_t>(1, 300));
      return t;
    }
    default: {
      H5Id t(H5Tcreate(H5T_COMPOUND, 16));
      H5Tinsert(t.get(), "a", 0, H5T_NATIVE_INT64);
      H5Tinsert(t.get(), "b", 8, H5T_NATIVE_DOUBLE);
      return t;
    }
  }
}

// A space: scalar, null, or simple of rank 1..3 with small (or, declared only, huge) dims.
H5Id PickSpace(FuzzedDataProvider& in, bool allow_huge, std::vector<hsize_t>* dims_out) {
  const int kind = in.ConsumeIntegralInRange(0, 5);
  if (kind == 0) return H5Id(H5Screate(H5S_SCALAR));
  if (kind == 1) return H5Id(H5Screate(H5S_NULL));
  const int rank = in.ConsumeIntegralInRange(1, 3);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  for (hsize_t& d : dims) {
    d = allow_huge && in.ConsumeBool() ? hsize_t{1} << in.ConsumeIntegralInRange(10, 40)
                                       : in.ConsumeIntegralInRange<hsize_t>(0, 20);
  }
  if (dims_out) *dims_out = dims;
  return H5Id(H5Screate_simple(rank, dims.data(), nullptr));
}

// Fills n elements of `type` with fuzzed bytes/values and writes them with `write`.
template <typename Write>
void WriteValues(FuzzedDataProvider& in, hid_t type, std::size_t n, Write write) {
  if (n > 4096) return;  // the element stays unwritten (the write takes all n elements)
  const H5T_class_t c = H5Tget_class(type);
  if (c == H5T_STRING && H5Tis_variable_str(type) > 0) {
    std::vector<std::string> texts(n);
    std::vector<const char*> ptrs(n);
    for (std::size_t i = 0; i < n; ++i) {
      texts[i] = in.ConsumeRandomLengthString(200);
      ptrs[i] = texts[i].c_str();
    }
    write(type, ptrs.data());
    return;
  }
  const std::size_t size = H5Tget_size(type);
  std::vector<unsigned char> bytes(n * size);
  if (c == H5T_FLOAT && size == 8) {
    for (std::size_t i = 0; i < n; ++i) {
      const double v = PickDouble(in);
      std::memcpy(bytes.data() + i * 8, &v, 8);
    }
  } else if (c == H5T_INTEGER && size == 8) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::int64_t v = PickInt(in);
      std::memcpy(bytes.data() + i * 8, &v, 8);
    }
  } else {
    const std::vector<unsigned char> raw = in.ConsumeBytes<unsigned char>(bytes.size());
    std::copy(raw.begin(), raw.end(), bytes.begin());
  }
  write(type, bytes.data());
}

void ReplaceAttribute(FuzzedDataProvider& in, hid_t file) {
  const H5Id g = PickGroup(in, file);
  const std::string name = Pick(in, kAttributeNames, std::size(kAttributeNames));
  if (name.empty()) return;
  if (H5Aexists(g.get(), name.c_str()) > 0) H5Adelete(g.get(), name.c_str());
  if (in.ConsumeIntegralInRange(0, 7) == 0) return;  // deleted only
  const H5Id type = PickType(in);
  const H5Id space = PickSpace(in, false, nullptr);
  const H5Id attr(H5Acreate2(g.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                             H5P_DEFAULT));
  if (!attr.valid()) return;
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n <= 0) return;
  WriteValues(in, type.get(), static_cast<std::size_t>(n),
              [&](hid_t t, const void* data) { H5Awrite(attr.get(), t, data); });
}

void ReplaceDataset(FuzzedDataProvider& in, hid_t file) {
  const H5Id g = PickGroup(in, file);
  const std::string name = Pick(in, kDatasetNames, std::size(kDatasetNames));
  if (name.empty() || name.find('/') != std::string::npos) return;
  if (H5Lexists(g.get(), name.c_str(), H5P_DEFAULT) > 0) H5Ldelete(g.get(), name.c_str(), H5P_DEFAULT);
  if (in.ConsumeIntegralInRange(0, 7) == 0) return;  // deleted only
  const H5Id type = PickType(in);
  std::vector<hsize_t> dims;
  const H5Id space = PickSpace(in, true, &dims);
  H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  bool huge = false;
  for (hsize_t d : dims) huge |= d > 4096;
  if (!dims.empty() && (huge || in.ConsumeBool())) {
    std::vector<hsize_t> chunk(dims.size());
    for (std::size_t i = 0; i < dims.size(); ++i) {
      chunk[i] = std::max<hsize_t>(1, std::min<hsize_t>(dims[i], in.ConsumeIntegralInRange(1, 64)));
    }
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    if (in.ConsumeIntegralInRange(0, 5) == 0) H5Pset_deflate(dcpl.get(), 1);
  } else if (!dims.empty() && in.ConsumeIntegralInRange(0, 7) == 0) {
    // Raw data in another file (here: one of this process; never a system file).
    const std::string other = Folder() + "/external.bin";
    if (access(other.c_str(), F_OK) != 0) {
      FILE* f = fopen(other.c_str(), "wb");
      if (f) {
        const std::string zeros(1 << 16, '\1');
        fwrite(zeros.data(), 1, zeros.size(), f);
        fclose(f);
      }
    }
    H5Pset_external(dcpl.get(), other.c_str(), 0, 1 << 16);
  }
  const H5Id set(H5Dcreate2(g.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                            dcpl.get(), H5P_DEFAULT));
  if (!set.valid()) return;
  if (huge || in.ConsumeIntegralInRange(0, 3) == 0) return;  // declared, never written
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n <= 0 || n > 4096) return;
  WriteValues(in, type.get(), static_cast<std::size_t>(n), [&](hid_t t, const void* data) {
    H5Dwrite(set.get(), t, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  });
}

// One value of an existing numeric dataset set to NaN, inf, a negative or a huge number.
void SetValue(FuzzedDataProvider& in, hid_t file) {
  const H5Id g = PickGroup(in, file);
  const std::string name = Pick(in, kDatasetNames, std::size(kDatasetNames));
  if (name.empty() || name.find('/') != std::string::npos ||
      H5Lexists(g.get(), name.c_str(), H5P_DEFAULT) <= 0) {
    return;
  }
  H5L_info_t info{};
  if (H5Lget_info(g.get(), name.c_str(), &info, H5P_DEFAULT) < 0 || info.type != H5L_TYPE_HARD) return;
  H5O_info_t object{};
  if (H5Oget_info_by_name(g.get(), name.c_str(), &object, H5P_DEFAULT) < 0 ||
      object.type != H5O_TYPE_DATASET) {
    return;
  }
  const H5Id set(H5Dopen2(g.get(), name.c_str(), H5P_DEFAULT));
  const H5Id space(H5Dget_space(set.get()));
  const H5Id type(H5Dget_type(set.get()));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 3) return;
  hsize_t dims[3] = {}, start[3] = {}, one[3] = {1, 1, 1};
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  for (int i = 0; i < rank; ++i) {
    // Not into the huge chunked datasets ReplaceDataset declares: libhdf5 1.10's
    // H5Dwrite of one element there crashed in the harness itself (H5B_find).
    if (dims[i] == 0 || dims[i] > 4096) return;
    start[i] = in.ConsumeIntegralInRange<hsize_t>(0, std::min<hsize_t>(dims[i], 1 << 20) - 1);
  }
  H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, one, nullptr);
  const H5Id mem(H5Screate_simple(1, one, nullptr));
  if (H5Tget_class(type.get()) == H5T_INTEGER) {
    const std::int64_t v = PickInt(in);
    H5Dwrite(set.get(), H5T_NATIVE_INT64, mem.get(), space.get(), H5P_DEFAULT, &v);
  } else if (H5Tget_class(type.get()) == H5T_FLOAT) {
    const double v = PickDouble(in);
    H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, mem.get(), space.get(), H5P_DEFAULT, &v);
  }
}

// An object replaced by a soft link, an external link, a hard link to another
// object, or a new group.
void ReplaceLink(FuzzedDataProvider& in, hid_t file) {
  const H5Id g = PickGroup(in, file);
  std::string name = in.ConsumeBool() ? Pick(in, kDatasetNames, std::size(kDatasetNames))
                                      : std::to_string(in.ConsumeIntegralInRange(0, 4));
  if (in.ConsumeIntegralInRange(0, 5) == 0) name = "parts";
  if (name.empty() || name.find('/') != std::string::npos || name == ".") return;
  if (H5Lexists(g.get(), name.c_str(), H5P_DEFAULT) > 0) H5Ldelete(g.get(), name.c_str(), H5P_DEFAULT);
  const char* const targets[] = {"/parts/0", "/parts", "/", "/parts/1/state_norm",
                                 "/parts/0/t", "/nowhere"};
  const std::string target = targets[in.ConsumeIntegralInRange<std::size_t>(0, 5)];
  switch (in.ConsumeIntegralInRange(0, 3)) {
    case 0:
      H5Lcreate_soft(target.c_str(), g.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
      break;
    case 1:
      H5Lcreate_external(SecondShard(in.ConsumeBool()).c_str(), target.c_str(), g.get(),
                         name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
      break;
    case 2:
      H5Lcreate_hard(file, target.c_str(), g.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
      break;
    default: {
      const H5Id created(H5Gcreate2(g.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      break;
    }
  }
}

// The number of edits made (0: the file is the valid shard).
int Forge(FuzzedDataProvider& in, const std::string& path) {
  const H5Id file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
  if (!file.valid()) abort();
  const int edits = in.ConsumeIntegralInRange(1, 6);
  int made = 0;
  for (int e = 0; e < edits && in.remaining_bytes() > 0; ++e, ++made) {
    switch (in.ConsumeIntegralInRange(0, 4)) {
      case 0:
      case 1:
        ReplaceAttribute(in, file.get());
        break;
      case 2:
        ReplaceDataset(in, file.get());
        break;
      case 3:
        SetValue(in, file.get());
        break;
      default:
        ReplaceLink(in, file.get());
        break;
    }
  }
  return made;
}

// What `merge` does with the forged shard 1/2 and the valid 2/2.
void ReadAndMerge(const std::string& forged, bool simulate) {
  const std::string& second = SecondShard(simulate);
  const shard::ShardFile a = shard::LoadShardFile(forged);
  const shard::ShardFile b = shard::LoadShardFile(second);
  shard::CheckShardSet({forged, second}, {a.header, b.header});
  if (simulate) {
    shard::SimulateExpectation e;
    const sim::Result layout = MakeSimulation(0, 1, false);
    e.trials = kTrials;
    e.horizon = kHorizon;
    e.seed = 3;
    e.t_grid = layout.t_grid;
    e.n = layout.n;
    e.m = layout.m;
    e.kappa = layout.kappa;
    const shard::SimulateShards shards({forged, second}, {a.header, b.header}, e);
    (void)shards.Merge();
  }
  std::map<std::string, std::vector<shard::Part>> by_key;
  for (const shard::ShardFile* f : {&a, &b}) {
    for (const shard::Part& p : f->parts) by_key[p.key].push_back(p);
  }
  for (auto& [key, parts] : by_key) {
    const shard::Part merged = shard::MergeParts(std::move(parts));
    if (merged.kind == shard::PartKind::kSimulation) sim::RequireFinite(merged.result);
    if (merged.kind == shard::PartKind::kWhole) (void)shard::WholeResultOf(merged, key);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  RestoreSecondShards();
  FuzzedDataProvider in(data, size);
  const bool simulate = in.ConsumeBool();
  const std::string path = Folder() + "/forged.h5";
  try {
    shard::SaveShardFile(path, MakeHeader(simulate, 1), MakeParts(simulate, 1));
  } catch (const boundcheck::InputError&) {
    abort();  // the valid shard must write
  }
  const int edits = Forge(in, path);
  try {
    ReadAndMerge(path, simulate);
  } catch (const boundcheck::InputError&) {
    if (edits == 0) abort();  // the valid shards must merge: the reader refuses too much
    // exit 2 at the command boundary
  } catch (const boundcheck::NumericalError&) {
    if (edits == 0) abort();
    // exit 3 (NaN or inf data), as the unsharded run ends
  }
  // Anything else escapes: std::terminate, a finding.
  unlink(path.c_str());
  return 0;
}
