#include "app/shard/shard_file.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "app/shard/result_h5.h"
#include "lib/untrusted_json.h"
#include "lib/enum_names.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/strings.h"

namespace boundcheck::shard {

namespace {

constexpr const char* kFormat = "boundcheck-shard";

constexpr auto kPartKindNames = MakeEnumNames<PartKind>({{PartKind::kSimulation, "simulation"},
                                                         {PartKind::kSamples, "samples"},
                                                         {PartKind::kWhole, "whole"}});

const char* ToString(PartKind kind) { return kPartKindNames.Name(kind); }

PartKind PartKindFromString(const std::string& text, const std::string& where) {
  if (const auto kind = kPartKindNames.Find(text)) return *kind;
  throw InputError(fmt::format("{}: part kind '{}' is unknown", where, text));
}

int ParseInt(std::string_view text) {
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) return -1;
  return value;
}

}  // namespace

ShardSpec ParseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  ShardSpec s;
  if (slash != std::string::npos) {
    s.k = ParseInt(std::string_view(text).substr(0, slash));
    s.n = ParseInt(std::string_view(text).substr(slash + 1));
  }
  if (slash == std::string::npos || s.k < 1 || s.n < 1 || s.k > s.n) {
    throw InputError(fmt::format("--shard: '{}' must be K/N with 1 <= K <= N", text));
  }
  if (s.n > kMaxShards) {
    throw InputError(
        fmt::format("--shard: N is {}, but must be at most {} (docs/cluster.md)", s.n, kMaxShards));
  }
  return s;
}

std::pair<std::int64_t, std::int64_t> PartRange(std::int64_t total, int k, int n) {
  // total <= kMaxRangeTotal (2^40) and k <= n <= kMaxShards, so total * k fits in int64;
  // RequirePart and the reader refuse larger totals before calling this.
  BOUNDCHECK_ASSERT(total >= 0 && total <= kMaxRangeTotal && k >= 1 && k <= n && n <= kMaxShards,
                    "PartRange: range outside the shard limits");
  return {total * (k - 1) / n, total * k / n};
}

std::string BuildIsa() {
  std::string isa;
#if defined(__AVX512F__)
  isa = "avx512f";
#elif defined(__AVX2__)
  isa = "avx2";
#elif defined(__AVX__)
  isa = "avx";
#else
  isa = "sse2";
#endif
#if defined(__FMA__)
  isa += " fma";
#endif
  return isa;
}

void WriteRunHeader(const H5Group& root, const RunHeader& h) {
  root.SetString("format", kFormat);
  root.SetString("command", h.command);
  root.SetString("version", h.version);
  root.SetString("build", h.build);
  root.SetString("plant_name", h.plant_name);
  root.SetString("plant", h.plant);
  root.SetString("options", h.options);
  root.SetUint("seed", h.seed);
  root.SetInt("shard_k", h.shard.k);
  root.SetInt("shard_n", h.shard.n);
  root.CreateGroup("parts");
}

RunHeader ReadRunHeader(const H5Group& root) {
  if (!root.HasAttribute("format") || root.GetString("format") != kFormat) {
    throw InputError(root.where() + " is not a boundcheck shard file (no format = '" + kFormat +
                     "'; write one with --shard K/N --save FILE.h5)");
  }
  RunHeader h;
  h.command = root.GetShortText("command");
  if (h.command != "simulate" && h.command != "check" && h.command != "certify") {
    throw InputError(fmt::format("{}: attribute 'command' is \"{}\", but must be simulate, check "
                                 "or certify",
                                 root.where(), h.command));
  }
  h.version = root.GetShortText("version");
  h.build = root.GetShortText("build");
  h.plant_name = root.GetShortText("plant_name");
  h.plant = root.GetString("plant");
  h.options = root.GetString("options", kMaxOptionsBytes);
  if (!ParseUntrustedJson(h.options, root.where() + " attribute 'options'").is_object()) {
    throw InputError(root.where() + ": attribute 'options' is not a JSON object, but must be one");
  }
  h.seed = root.GetUint("seed");
  const std::int64_t k = root.GetInt("shard_k"), n = root.GetInt("shard_n");
  if (n < 1 || n > kMaxShards || k < 1 || k > n) {
    throw InputError(fmt::format("{}: shard {}/{} is not K/N, but must be, with 1 <= K <= N <= {}",
                                 root.where(), k, n, kMaxShards));
  }
  h.shard.k = static_cast<int>(k);
  h.shard.n = static_cast<int>(n);
  return h;
}

H5Group PartsGroup(const H5Group& root) { return root.OpenGroup("parts"); }

void WritePartAttributes(const H5Group& g, const Part& part) {
  g.SetString("key", part.key);
  g.SetString("kind", ToString(part.kind));
  g.SetInt("from", part.from);
  g.SetInt("to", part.to);
  g.SetInt("total", part.total);
  if (part.begin != 0 || part.RangeEnd() != part.total) {
    g.SetInt("range_from", part.begin);
    g.SetInt("range_to", part.RangeEnd());
  }
}

void WritePart(const H5Group& parts, std::size_t index, const Part& part) {
  const H5Group g = parts.CreateGroup(std::to_string(index));
  WritePartAttributes(g, part);
  switch (part.kind) {
    case PartKind::kSimulation: {
      ResultWriter writer(g, part.result, part.from, part.to);
      writer.Append(part.result);
      writer.Finish(part.result.threads, part.result.seconds, part.result.fallback_solves);
      break;
    }
    case PartKind::kSamples: {
      g.SetInt("width", part.width);
      const H5Matrix m = H5Matrix::Create(g, "samples", part.to - part.from, part.width);
      std::vector<double> column(static_cast<std::size_t>(part.to - part.from));
      for (int c = 0; c < part.width; ++c) {
        for (std::size_t i = 0; i < column.size(); ++i) {
          column[i] = part.samples[i * static_cast<std::size_t>(part.width) + c];
        }
        m.WriteColumn(c, 0, std::span<const double>(column));
      }
      break;
    }
    case PartKind::kWhole:
      g.SetString("result", part.whole);
      break;
  }
}

Part ReadPartRange(const H5Group& g) {
  Part p;
  p.key = g.GetShortText("key");
  p.kind = PartKindFromString(g.GetShortText("kind"), g.where());
  p.from = g.GetInt("from");
  p.to = g.GetInt("to");
  p.total = g.GetInt("total");
  if (p.total < 1 || p.total > kMaxRangeTotal || p.from < 0 || p.to < p.from || p.to > p.total) {
    throw InputError(fmt::format("{}: part [{}, {}) of {} is not a range, but must be one with "
                                 "0 <= from <= to <= total and 1 <= total <= {}",
                                 g.where(), p.from, p.to, p.total, kMaxRangeTotal));
  }
  const bool has_from = g.HasAttribute("range_from"), has_to = g.HasAttribute("range_to");
  if (has_from != has_to) {
    throw InputError(fmt::format("{}: attribute '{}' is missing, but a batch range has both "
                                 "range_from and range_to",
                                 g.where(), has_from ? "range_to" : "range_from"));
  }
  if (has_from) {
    p.begin = g.GetInt("range_from");
    p.end = g.GetInt("range_to");
    if (p.kind != PartKind::kSimulation || p.begin < 0 || p.begin >= p.end || p.end > p.total ||
        p.from < p.begin || p.to > p.end) {
      throw InputError(fmt::format(
          "{}: part [{}, {}) of batch range [{}, {}) of {} is not a range, but must be a "
          "simulation with 0 <= range_from <= from <= to <= range_to <= total, range_from < "
          "range_to",
          g.where(), p.from, p.to, p.begin, p.end, p.total));
    }
  }
  return p;
}

Part ReadPart(const H5Group& g) {
  Part p = ReadPartRange(g);
  switch (p.kind) {
    case PartKind::kSimulation:
      p.result = ReadResult(g);
      if (p.result.trials_from != p.from || p.result.trials_to != p.to ||
          p.result.trials != p.total) {
        throw InputError(fmt::format(
            "{}: the simulation holds trials [{}, {}) of {}, but must hold the part's [{}, {}) of "
            "{}",
            g.where(), p.result.trials_from, p.result.trials_to, p.result.trials, p.from, p.to,
            p.total));
      }
      break;
    case PartKind::kSamples: {
      const std::int64_t width = g.GetInt("width");
      if (width < 1 || width > kMaxListLength) {
        throw InputError(fmt::format("{}: attribute 'width' is {}, but must be in [1, {}]",
                                     g.where(), width, kMaxListLength));
      }
      p.width = static_cast<int>(width);
      const H5Matrix m = H5Matrix::Open(g, "samples");
      if (m.rows() != p.to - p.from || m.cols() != p.width) {
        throw InputError(fmt::format("{}: dataset 'samples' is {} x {}, but must be {} x {} (the "
                                     "part's rows x width)",
                                     g.where(), m.rows(), m.cols(), p.to - p.from, p.width));
      }
      // The same cap as a simulation part's (result_h5.h): the storage sizes that
      // H5Matrix::Open checked are declared by the file itself.
      if (m.rows() * p.width > kMaxPartValues) {
        throw InputError(fmt::format("{}: dataset 'samples' is {} x {}, but a part may hold at "
                                     "most {} values",
                                     g.where(), m.rows(), p.width, kMaxPartValues));
      }
      p.samples.resize(static_cast<std::size_t>(m.rows() * p.width));
      for (int c = 0; c < p.width; ++c) {
        const std::vector<double> column = m.ReadColumn(c, 0, m.rows());
        for (std::size_t i = 0; i < column.size(); ++i) {
          // Every sample range holds norms (checks/expectation_checks.cc, the
          // control norms of certify): never negative. NaN and +inf are what
          // a run can produce and what the checks handle as the run does.
          if (column[i] < 0.0) {
            throw InputError(fmt::format("{}: samples[{}, {}] is {}, but must be >= 0 (a norm)",
                                         g.where(), i, c, column[i]));
          }
          p.samples[i * static_cast<std::size_t>(p.width) + c] = column[i];
        }
      }
      break;
    }
    case PartKind::kWhole:
      if (p.from != 0 || p.to != 1 || p.total != 1) {
        throw InputError(fmt::format("{}: a whole part is [{}, {}) of {}, but must be [0, 1) of 1",
                                     g.where(), p.from, p.to, p.total));
      }
      p.whole = g.GetString("result", kMaxOptionsBytes);
      WholeResultOf(p, g.where());  // validated now, used later
      break;
  }
  return p;
}

checks::CheckResult WholeResultOf(const Part& p, const std::string& where) {
  const nlohmann::json j = ParseUntrustedJson(p.whole, where + " attribute 'result'");
  checks::CheckResult r;
  try {
    r = checks::CheckResultFromJson(j);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: attribute 'result' is not a check result, but must be one "
                                 "({})",
                                 where, PrintableText(e.what(), 200)));
  }
  const auto fail = [&](const std::string& what, const std::string& value,
                        const std::string& rule) {
    throw InputError(fmt::format("{}: the result's {} is {}, but must be {}", where, what,
                                 PrintableText(value, 80), rule));
  };
  const std::size_t hash = p.key.rfind('#');
  if (hash == std::string::npos || r.claim != p.key.substr(0, hash)) {
    fail("claim", r.claim, fmt::format("the claim of the part's key '{}'", p.key));
  }
  if (r.trials < 0 || r.trials > kMaxRangeTotal) {
    fail("trials", std::to_string(r.trials), fmt::format("in [0, {}]", kMaxRangeTotal));
  }
  if (r.violations < 0 || r.violations > r.trials) {
    fail("violations", std::to_string(r.violations),
         fmt::format("in [0, trials = {}]", r.trials));
  }
  if (r.violation_trials.size() >
      std::min<std::size_t>(static_cast<std::size_t>(r.violations), checks::kMaxRecordedViolations)) {
    fail("violation_trials", fmt::format("a list of {}", r.violation_trials.size()),
         fmt::format("at most min(violations = {}, {}) long", r.violations,
                     checks::kMaxRecordedViolations));
  }
  for (std::size_t i = 0; i < r.violation_trials.size(); ++i) {
    const std::int64_t t = r.violation_trials[i];
    if (t < 0 || t >= r.trials || (i > 0 && t <= r.violation_trials[i - 1])) {
      fail(fmt::format("violation_trials[{}]", i), std::to_string(t),
           fmt::format("increasing and in [0, trials = {})", r.trials));
    }
  }
  const auto probability = [&](const char* name, double v) {
    if (!std::isnan(v) && !(v >= 0.0 && v <= 1.0)) fail(name, fmt::format("{}", v), "in [0, 1] (or none)");
  };
  probability("p_fail", r.p_fail);
  probability("p_pass", r.p_pass);
  probability("p_fail_holm", r.p_fail_holm);
  probability("p_pass_holm", r.p_pass_holm);
  return r;
}

void SaveShardFile(const std::string& path, const RunHeader& header,
                   const std::vector<Part>& parts) {
  const H5File file = H5File::Create(path);
  const H5Group root = file.Root();
  WriteRunHeader(root, header);
  const H5Group group = PartsGroup(root);
  for (std::size_t i = 0; i < parts.size(); ++i) WritePart(group, i, parts[i]);
}

std::size_t CountParts(const H5Group& parts) {
  const std::vector<std::string> names = parts.LinkNames();
  std::vector<bool> seen(names.size(), false);
  for (const std::string& name : names) {
    const int i = ParseInt(name);
    if (i < 0 || static_cast<std::size_t>(i) >= names.size() || std::to_string(i) != name ||
        seen[static_cast<std::size_t>(i)]) {
      throw InputError(fmt::format("{}: link '{}' is there, but the parts must be named 0 to {}",
                                   parts.where(), PrintableText(name, 40), names.size() - 1));
    }
    seen[static_cast<std::size_t>(i)] = true;
  }
  return names.size();
}

void RequirePartOfShard(const Part& p, ShardSpec spec, const std::string& where) {
  if (p.kind == PartKind::kWhole) return;
  const auto [offset, offset_to] = PartRange(p.RangeEnd() - p.begin, spec.k, spec.n);
  const std::int64_t from = p.begin + offset, to = p.begin + offset_to;
  if (p.from != from || p.to != to) {
    throw InputError(fmt::format("{}: part '{}' holds [{}, {}) of {}, but shard {}/{} must hold "
                                 "[{}, {})",
                                 where, p.key, p.from, p.to, p.total, spec.k, spec.n, from, to));
  }
}

ShardFile LoadShardFile(const std::string& path) {
  const H5File file = H5File::OpenReadOnly(path);
  const H5Group root = file.Root();
  ShardFile out;
  out.path = path;
  out.header = ReadRunHeader(root);
  const H5Group parts = PartsGroup(root);
  const std::size_t count = CountParts(parts);
  for (std::size_t i = 0; i < count; ++i) {
    const H5Group g = parts.OpenGroup(std::to_string(i));
    out.parts.push_back(ReadPart(g));
    RequirePartOfShard(out.parts.back(), out.header.shard, g.where());
  }
  return out;
}

void CheckShardSet(const std::vector<std::string>& paths, const std::vector<RunHeader>& headers) {
  if (headers.empty()) throw InputError("merge: no shard files given");
  const RunHeader& f = headers.front();
  const auto differ = [&](std::size_t i, const char* what, const std::string& a,
                          const std::string& b) {
    throw InputError(
        fmt::format("merge: {} and {} are not shards of one run: their {} differ "
                    "('{}' against '{}')",
                    paths[0], paths[i], what, a.size() > 200 ? a.substr(0, 200) + "..." : a,
                    b.size() > 200 ? b.substr(0, 200) + "..." : b));
  };
  std::map<int, std::size_t> seen;
  for (std::size_t i = 0; i < headers.size(); ++i) {
    const RunHeader& h = headers[i];
    if (h.command != f.command) differ(i, "commands", f.command, h.command);
    if (h.version != f.version) differ(i, "boundcheck versions", f.version, h.version);
    if (h.build != f.build) {
      differ(i, "builds (instruction sets; build every shard's binary alike, docs/cluster.md)",
             f.build, h.build);
    }
    if (h.plant_name != f.plant_name || h.plant != f.plant) {
      differ(i, "plants", f.plant_name, h.plant_name);
    }
    if (h.options != f.options) differ(i, "options", f.options, h.options);
    if (h.seed != f.seed) differ(i, "seeds", std::to_string(f.seed), std::to_string(h.seed));
    if (h.shard.n != f.shard.n) {
      differ(i, "shard counts N", std::to_string(f.shard.n), std::to_string(h.shard.n));
    }
    const auto [it, fresh] = seen.emplace(h.shard.k, i);
    if (!fresh) {
      throw InputError(fmt::format("merge: shard {}/{} is given twice ({} and {})", h.shard.k,
                                   h.shard.n, paths[it->second], paths[i]));
    }
  }
  // N <= kMaxShards (ReadRunHeader): the loop is short; the list named is shorter.
  std::vector<std::string> missing;
  int count = 0;
  for (int k = 1; k <= f.shard.n; ++k) {
    if (seen.count(k) != 0) continue;
    if (++count <= 20) missing.push_back(fmt::format("{}/{}", k, f.shard.n));
  }
  if (count > 20) missing.push_back(fmt::format("and {} more", count - 20));
  if (count > 0) {
    throw InputError(fmt::format("merge: missing shard{} {} (the run has {} shards)",
                                 count == 1 ? "" : "s", Join(missing, ", "), f.shard.n));
  }
}

Part MergeParts(std::vector<Part> parts) {
  if (parts.empty()) throw InputError("merge: no parts");
  std::sort(parts.begin(), parts.end(), [](const Part& a, const Part& b) {
    return a.from != b.from ? a.from < b.from : a.to < b.to;
  });
  const Part& f = parts.front();
  std::int64_t next = f.begin;
  for (const Part& p : parts) {
    if (p.key != f.key || p.kind != f.kind || p.total != f.total || p.width != f.width ||
        p.begin != f.begin || p.RangeEnd() != f.RangeEnd()) {
      throw InputError(
          fmt::format("merge: parts of '{}' and '{}' do not belong together", f.key, p.key));
    }
    if (p.from != next) {
      throw InputError(fmt::format("merge: range '{}' has {} [{}, {}) (of {}): a part is {}", f.key,
                                   p.from > next ? "no trials in" : "trials twice in",
                                   std::min(next, p.from), std::max(next, p.from), f.total,
                                   p.from > next ? "missing" : "duplicated"));
    }
    next = p.to;
  }
  if (next != f.RangeEnd()) {
    throw InputError(fmt::format("merge: range '{}' has no trials in [{}, {}): a part is missing",
                                 f.key, next, f.RangeEnd()));
  }
  if (parts.size() == 1) return std::move(parts.front());
  Part out;
  out.key = f.key;
  out.kind = f.kind;
  out.from = f.begin;
  out.to = f.RangeEnd();
  out.total = f.total;
  out.begin = f.begin;
  out.end = f.end;
  out.width = f.width;
  switch (f.kind) {
    case PartKind::kSimulation: {
      std::vector<sim::Result> results;
      for (Part& p : parts) {
        if (p.to > p.from) results.push_back(std::move(p.result));
      }
      out.result = sim::MergeShards(results);
      break;
    }
    case PartKind::kSamples:
      for (const Part& p : parts)
        out.samples.insert(out.samples.end(), p.samples.begin(), p.samples.end());
      break;
    case PartKind::kWhole:
      throw InputError(fmt::format("merge: the result of '{}' is given twice", f.key));
  }
  return out;
}

std::vector<char> PartImage(const Part& part) {
  const H5File file = H5File::CreateInMemory("part:" + part.key);
  const H5Group root = file.Root();
  root.SetString("format", "boundcheck-part");
  WritePart(root, 0, part);
  return file.Image();
}

Part PartFromImage(std::span<const char> image, const std::string& name) {
  const H5File file = H5File::OpenImage(image, name);
  return ReadPart(file.Root().OpenGroup("0"));
}

}  // namespace boundcheck::shard
