#include "checks/trial_split.h"

namespace boundcheck::checks {

sim::Result SimulateTrials(TrialSplit* split, const std::string& key, const Problem& problem,
                           const sim::Options& options) {
  if (split == nullptr) return sim::Simulate(problem, options);
  return split->Simulate(key, problem, options);
}

std::vector<double> SampleTrials(TrialSplit* split, const std::string& key, std::int64_t count,
                                 int width, const SampleFill& fill) {
  if (split != nullptr) return split->Sample(key, count, width, fill);
  std::vector<double> out(static_cast<std::size_t>(count * width));
  if (count > 0) fill(0, count, out.data());
  return out;
}

}  // namespace boundcheck::checks
