// boundcheck-mpi: the subcommands of `boundcheck` over MPI ranks.
//   mpirun -np R boundcheck-mpi certify PLANT.toml [...]
// simulate, check and certify split every Monte Carlo trial range into R equal
// contiguous parts (rank r runs part r + 1, with --threads threads), exchange
// the parts exactly as `--shard K/N --save` + `merge` would (the same Parts,
// as in-memory HDF5 images; app/shard/trial_split_impl.h), and rank 0 prints
// and writes what `boundcheck` would (byte-identical reports with
// --deterministic). simulate without --dump exchanges no per-trial values:
// each rank keeps its part and the quantiles come from distributed selection
// (app/shard/simulate_run.h ReduceSimulationOverRanks, lib/distributed_quantile.h);
// with --dump (one file holding every trial's row) the parts go to rank 0. The
// other subcommands run on rank 0 alone. An error on any rank aborts the job
// with the command's exit code (lib/errors.h).
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>

#include "app/cli/commands.h"
#include "app/mpi/mpi_exchange.h"
#include "lib/errors.h"

namespace {

[[noreturn]] void Fail(int rank, const std::string& message, int code) {
  std::cerr << "boundcheck-mpi" << (rank > 0 ? " (rank " + std::to_string(rank) + ")" : "") << ": "
            << message << "\n";
  std::cerr.flush();
  MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

// Open MPI's point-to-point layer for a job whose ranks share one node: ob1 (over shared
// memory) instead of UCX, which spends about 0.2 s per rank probing network transports
// at MPI_Init on these machines (a tenth of a short `simulate`; bench_mpi). Only when
// mpirun says every rank is local (OMPI_COMM_WORLD_LOCAL_SIZE == OMPI_COMM_WORLD_SIZE)
// and the user has not chosen a PML (OMPI_MCA_pml unset): a multi-node job, another MPI
// or an explicit choice are left alone. It changes no result (docs/cluster.md).
void PreferSharedMemoryOnOneNode() {
  const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  const char* world = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (local == nullptr || world == nullptr || std::getenv("OMPI_MCA_pml") != nullptr) return;
  if (std::string(local) == std::string(world)) setenv("OMPI_MCA_pml", "ob1", 0);
}

}  // namespace

int main(int argc, char** argv) {
  PreferSharedMemoryOnOneNode();
  MPI_Init(&argc, &argv);
  boundcheck::mpi::MpiExchange exchange(MPI_COMM_WORLD);
  const int rank = exchange.rank();
  // One progress report per job: rank 0's.
  if (rank != 0) setenv("BOUNDCHECK_PROGRESS", "off", 1);
  CLI::App app{
      "boundcheck-mpi: the boundcheck subcommands with every Monte Carlo range split "
      "over the MPI ranks"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(BOUNDCHECK_VERSION));
  boundcheck::cli::Action action;
  boundcheck::cli::RegisterCommands(app, action, &exchange);
  // Only rank 0 prints a refused command line; every rank exits with its code.
  if (const std::optional<int> rc = boundcheck::cli::ParseCommandLine(app, argc, argv, rank == 0)) {
    MPI_Finalize();
    return *rc;
  }
  const std::string command = app.get_subcommands().front()->get_name();
  int rc = boundcheck::kExitOk;
  if (boundcheck::cli::SplitsOverRanks(command) || rank == 0) {
    rc = boundcheck::cli::RunAction(action, [rank](const std::string& message, int code) {
      Fail(rank, message, code);
    });
  }
  // Every rank leaves with rank 0's exit code (mpirun reports a non-zero one).
  MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return rc;
}
