// A consumer of the installed package: loads a plant file and prints T_0
// (prop:estim-bound-all-time) and the number of registered checks, as
//   T0 <value or null>
//   checks <count>
// Usage: consumer PLANT_FILE
#include <iostream>

#include <boundcheck/boundcheck.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: consumer PLANT_FILE\n";
    return 2;
  }
  try {
    const boundcheck::Problem problem = boundcheck::LoadPlantFile(argv[1]);
    const boundcheck::bounds::Quantities q = boundcheck::bounds::ComputeQuantities(problem);
    std::cout << "T0 ";
    if (q.T0) {
      std::cout << *q.T0 << "\n";
    } else {
      std::cout << "null\n";
    }
    std::cout << "checks " << boundcheck::checks::AllChecks().size() << "\n";
  } catch (const boundcheck::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return 0;
}
