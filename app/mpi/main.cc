// boundcheck-mpi: the subcommands of `boundcheck` over MPI ranks.
//   mpirun -np R boundcheck-mpi certify PLANT.toml [...]
// simulate, check and certify split every Monte Carlo trial range into R equal
// contiguous parts (rank r runs part r + 1, with --threads threads), exchange
// the parts exactly as `--shard K/N --save` + `merge` would (the same Parts,
// as in-memory HDF5 images; app/shard/trial_split_impl.h), and rank 0 prints
// and writes what `boundcheck` would (byte-identical reports with
// --deterministic). The other subcommands run on rank 0 alone. An error on any
// rank aborts the job with the command's exit code (lib/errors.h).
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>

#include "app/cli/commands.h"
#include "app/cli/options.h"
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

}  // namespace

int main(int argc, char** argv) {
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
  boundcheck::cli::RegisterBounds(app, action);
  boundcheck::cli::RegisterSimulate(app, action, &exchange);
  boundcheck::cli::RegisterCheckCommand(app, action, &exchange);
  boundcheck::cli::RegisterCertify(app, action, &exchange);
  boundcheck::cli::RegisterSummary(app, action);
  boundcheck::cli::RegisterMerge(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = rank == 0 ? app.exit(e) : (e.get_exit_code() == 0 ? 0 : 1);
    MPI_Finalize();
    return rc == 0 ? 0 : boundcheck::kExitBadInput;
  }
  const std::string command = app.get_subcommands().front()->get_name();
  const bool split = command == "simulate" || command == "check" || command == "certify";
  int rc = boundcheck::kExitOk;
  try {
    if (split || rank == 0) rc = action ? action() : boundcheck::kExitBadInput;
  } catch (...) {
    // The exit code of `boundcheck` for the same exception (app/cli/options.h).
    std::string message;
    const int code = boundcheck::cli::ExitCodeOfException(std::current_exception(), message);
    Fail(rank, message, code);
  }
  // Every rank leaves with rank 0's exit code (mpirun reports a non-zero one).
  MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Finalize();
  return rc;
}
