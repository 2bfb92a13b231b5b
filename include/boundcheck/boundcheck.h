#pragma once
// boundcheck as a C++ component: one header for a consumer of the installed
// package (find_package(boundcheck REQUIRED); link boundcheck::boundcheck).
//
//   // A plant file with overrides, as `boundcheck --set controller.u_max=3` (recorded
//   // in problem.overrides, validated as the file is):
//   const boundcheck::Problem problem =
//       boundcheck::LoadPlant("plant.toml", {"controller.u_max=3"});
//   const boundcheck::bounds::Quantities q = boundcheck::bounds::ComputeQuantities(problem);
//   if (q.T0) std::cout << "T_0 = " << *q.T0 << "\n";  // prop:estim-bound-all-time
//   std::cout << boundcheck::bounds::ToJson(q, problem).dump(2);  // = `bounds --json`
//   boundcheck::sim::Options o;  // threads 0: every core, as the command and Python
//   o.trials = 1000;
//   const boundcheck::sim::Result r = boundcheck::sim::Simulate(problem, o);
//
// Defaults are the command's in every layer: ComputeQuantities computes what `bounds`
// does (the design searches and the certified alternative only when asked for, as
// `bounds --design` / `--certified-alternative`), sim::Options what `simulate` does.
//
// The layers keep their own headers (installed beside this one with their
// paths: lib/, bounds/, checks/); this header includes the entry points:
//   lib/plant_source.h   LoadPlant (a TOML or JSON plant file with --set overrides)
//   lib/plant_file.h     LoadPlantFile, ParsePlantToml (TOML or JSON plant files)
//   bounds/quantities_io.h  ToJson / ToTable: `bounds --json` and its table
//   lib/problem.h        Problem, everything a plant file says
//   bounds/quantities.h  ComputeQuantities and every explicit quantity of the paper
//   lib/sim/simulator.h  sim::Simulate, the Monte Carlo of Algorithm 1
//   checks/registry.h    checks::RunChecks, the claims of the paper as checks
// Errors: lib/errors.h (InputError for bad input, NumericalError).

#include "bounds/quantities.h"
#include "bounds/quantities_io.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/plant_source.h"
#include "lib/problem.h"
#include "lib/quantile.h"
#include "lib/sim/simulator.h"
