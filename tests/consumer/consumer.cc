// A consumer of the installed package: loads a plant file (with --set overrides, as
// KEY=VALUE arguments), and prints T_0 (prop:estim-bound-all-time) as the quantities
// give it and as their JSON (`boundcheck bounds --json`) does, the number of registered
// checks, and the largest control of a short simulation, as
//   T0 <value or null>
//   T0_json <value or null>
//   checks <count>
//   max_control <value>
// Usage: consumer PLANT_FILE [TABLE.KEY=VALUE...]
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include <boundcheck/boundcheck.h>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: consumer PLANT_FILE [TABLE.KEY=VALUE...]\n";
    return 2;
  }
  try {
    const std::vector<std::string> overrides(argv + 2, argv + argc);
    const boundcheck::Problem problem = boundcheck::LoadPlant(argv[1], overrides);
    const boundcheck::bounds::Quantities q = boundcheck::bounds::ComputeQuantities(problem);
    std::cout << "T0 ";
    if (q.T0) {
      std::cout << *q.T0 << "\n";
    } else {
      std::cout << "null\n";
    }
    std::cout << "T0_json " << boundcheck::bounds::ToJson(q, problem)["quantities"]["T0"].dump() << "\n";
    std::cout << "checks " << boundcheck::checks::AllChecks().size() << "\n";
    boundcheck::sim::Options o;
    o.trials = 20;
    o.horizon = 10;
    const boundcheck::sim::Result r = boundcheck::sim::Simulate(problem, o);
    std::cout << "max_control "
              << *std::max_element(r.max_control_norm.begin(), r.max_control_norm.end()) << "\n";
  } catch (const boundcheck::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return 0;
}
