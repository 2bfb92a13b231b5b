// Scale-out figures (docs/cluster.md), as ratios measured in one run:
//   1. the same simulate run as 2 MPI ranks x 1 thread (boundcheck-mpi) against
//      1 process x 2 threads (boundcheck): rate ratio, target >= 0.9, at a long
//      horizon (65536 trials x 20000 steps) and at a short one (10^6 trials x
//      1000 steps, where exchanging every trial's values cost as much as the
//      simulation: the ranks now select the quantiles, lib/distributed_quantile.h),
//      and there the peak memory (the largest process of the job: rank 0 or
//      another) against the threaded run's, target <= 1.5 (issue 29 item 2);
//   2. `boundcheck merge` of 2 simulate shards against the time of the run
//      the shards make up.
// Wall time of the whole commands, as a user sees them (process start, MPI
// start-up, the exchange of the parts and the output included); beside it the
// start-up alone (`mpirun -np 2 boundcheck-mpi --version` against `boundcheck
// --version`), which a longer run pays once. 1-process and 2-rank runs alternate
// (5 pairs, best of each), so load from other jobs hits both alike. The run is
// about 5 s per command at 2.4e8 steps/s; `bench_mpi 0.1` runs everything 10x shorter.
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

#ifndef BOUNDCHECK_MPI_BINARY
#define BOUNDCHECK_MPI_BINARY ""
#define MPIEXEC_BINARY ""
#endif

struct Run {
  double seconds = 0.0;
  double peak_mb = 0.0;  // the largest resident set of the command's processes
};

// Wall seconds and peak memory of `command` (stdout and stderr discarded; run by
// /bin/sh, whose wait4 rusage covers every process it waited for, mpirun's ranks
// included); exits on failure.
Run RunCommand(const std::string& command) {
  const std::string line = command + " > /dev/null 2>&1";
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  struct rusage usage {};
  const pid_t waited = wait4(pid, &status, 0, &usage);
  Run r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.peak_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;  // kB on Linux
  if (pid < 0 || waited != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "bench_mpi: failed (%d): %s\n", status, command.c_str());
    std::exit(1);
  }
  return r;
}

double TimeCommand(const std::string& command) { return RunCommand(command).seconds; }

}  // namespace

int main(int argc, char** argv) {
  const double scale = argc > 1 ? std::atof(argv[1]) : 1.0;
  const std::string bc = BOUNDCHECK_BINARY;
  const std::string mpi = BOUNDCHECK_MPI_BINARY;
  const auto trials = static_cast<long long>(std::max(64.0, 65536 * scale));
  const long long horizon = 20000;
  const std::string sim =
      fmt::format("simulate --example plant1 --trials {} --horizon {} --json", trials, horizon);
  std::printf("bench_mpi: plant 1 (n = 2, m = 1, kappa = 2); merge: %lld trials x %lld steps\n",
              trials, horizon);

  if (mpi.empty()) {
    std::printf(
        "2 ranks x 1 thread vs 1 process x 2 threads: not measured (boundcheck-mpi was not "
        "built: MPI not found)\n");
  } else {
    const std::string mpirun = fmt::format(
        "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 {} --oversubscribe -np 2 {}",
        MPIEXEC_BINARY, mpi);
    double start_one = 1e300, start_two = 1e300;
    for (int pair = 0; pair < 5; ++pair) {
      start_one = std::min(start_one, TimeCommand(bc + " --version"));
      start_two = std::min(start_two, TimeCommand(mpirun + " --version"));
    }
    std::printf("start-up alone: boundcheck %.3f s, mpirun -np 2 boundcheck-mpi %.3f s\n",
                start_one, start_two);
    // One horizon: 1-process and 2-rank runs alternate, best of each.
    const auto compare = [&](long long n, long long t, int pairs, bool memory) {
      const std::string cmd =
          fmt::format("simulate --example plant1 --trials {} --horizon {} --json", n, t);
      const double work = static_cast<double>(n) * static_cast<double>(t);
      double one = 1e300, two = 1e300, lo = 1e300, hi = 0.0, mem_one = 0.0, mem_two = 0.0;
      for (int pair = 0; pair < pairs; ++pair) {
        const Run a = RunCommand(bc + " " + cmd + " --threads 2");
        const Run b = RunCommand(mpirun + " " + cmd + " --threads 1");
        one = std::min(one, a.seconds);
        two = std::min(two, b.seconds);
        lo = std::min(lo, a.seconds / b.seconds);
        hi = std::max(hi, a.seconds / b.seconds);
        mem_one = std::max(mem_one, a.peak_mb);
        mem_two = std::max(mem_two, b.peak_mb);
      }
      std::printf("%lld trials x %lld steps:\n", n, t);
      std::printf("  1 process x 2 threads: %.3g steps/s (%.2f s, peak %.0f MB)\n", work / one, one,
                  mem_one);
      std::printf("  2 MPI ranks x 1 thread: %.3g steps/s (%.2f s, largest process %.0f MB)\n",
                  work / two, two, mem_two);
      std::printf("  ratio (2 ranks / 2 threads): %.2f (pairs %.2f-%.2f); target >= 0.9: %s\n",
                  one / two, lo, hi, one / two >= 0.9 ? "met" : "NOT met");
      std::printf("  the same ratio without the start-up of each (the work, exchange and output): %.2f\n",
                  (one - start_one) / (two - start_two));
      if (memory) {
        std::printf("  memory ratio (largest rank / threaded run): %.2f; target <= 1.5: %s\n",
                    mem_two / mem_one, mem_two <= 1.5 * mem_one ? "met" : "NOT met");
      } else {  // small runs: the MPI runtime's own ~30 MB per rank dominates
        std::printf("  memory ratio (largest rank / threaded run): %.2f (no target here)\n",
                    mem_two / mem_one);
      }
    };
    compare(trials, horizon, 5, false);
    compare(static_cast<long long>(std::max(64.0, 1e6 * scale)), 1000, 3, true);
  }

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / fmt::format("bench_mpi_{}", ::getpid());
  std::filesystem::create_directories(dir);
  double run = 0.0;
  for (int k = 1; k <= 2; ++k) {
    run += TimeCommand(fmt::format("{} {} --threads 1 --shard {}/2 --save {}", bc, sim, k,
                                   (dir / fmt::format("s{}.h5", k)).string()));
  }
  const double merge = TimeCommand(
      fmt::format("{} merge {} {} --json", bc, (dir / "s2.h5").string(), (dir / "s1.h5").string()));
  std::filesystem::remove_all(dir);
  std::printf("merge of 2 simulate shards: %.3f s against %.2f s of running them (%.2f%%)\n", merge,
              run, 100.0 * merge / run);
  return 0;
}
