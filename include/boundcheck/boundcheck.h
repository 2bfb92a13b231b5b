#pragma once
// boundcheck as a C++ component: one header for a consumer of the installed
// package (find_package(boundcheck REQUIRED); link boundcheck::boundcheck).
//
//   const boundcheck::Problem problem = boundcheck::LoadPlantFile("plant.toml");
//   const boundcheck::bounds::Quantities q = boundcheck::bounds::ComputeQuantities(problem);
//   if (q.T0) std::cout << "T_0 = " << *q.T0 << "\n";  // prop:estim-bound-all-time
//
// The layers keep their own headers (installed beside this one with their
// paths: lib/, bounds/, checks/); this header includes the entry points:
//   lib/plant_file.h     LoadPlantFile, ParsePlantToml (TOML or JSON plant files)
//   lib/problem.h        Problem, everything a plant file says
//   bounds/quantities.h  ComputeQuantities and every explicit quantity of the paper
//   lib/sim/simulator.h  sim::Simulate, the Monte Carlo of Algorithm 1
//   checks/registry.h    checks::RunChecks, the claims of the paper as checks
// Errors: lib/errors.h (InputError for bad input, NumericalError).

#include "bounds/quantities.h"
#include "checks/registry.h"
#include "lib/errors.h"
#include "lib/plant_file.h"
#include "lib/problem.h"
#include "lib/quantile.h"
#include "lib/sim/simulator.h"
