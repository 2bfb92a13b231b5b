#include "lib/sim/bound_curve.h"

#include <utility>

#include "lib/enum_names.h"

namespace boundcheck::sim {

namespace {

constexpr auto kQuantityNames =
    MakeEnumNames<BoundQuantity>({{BoundQuantity::kStateNorm, "state_norm"},
                                  {BoundQuantity::kSubsampledStateNorm, "subsampled_state_norm"},
                                  {BoundQuantity::kEstimationError, "estimation_error"}});

}  // namespace

const char* ToString(BoundQuantity q) { return kQuantityNames.Name(q); }

BoundCurve BoundCurve::FromFunction(std::string name, BoundQuantity quantity, std::int64_t start,
                                    std::function<double(std::int64_t)> b) {
  BoundCurve c;
  c.name = std::move(name);
  c.quantity = quantity;
  c.start = start;
  c.evaluate = [b = std::move(b)](std::int64_t first, std::int64_t count, double* out) {
    for (std::int64_t k = 0; k < count; ++k) out[k] = b(first + k);
  };
  return c;
}

BoundCurve BoundCurve::Constant(std::string name, BoundQuantity quantity, std::int64_t start,
                                double level) {
  BoundCurve c;
  c.name = std::move(name);
  c.quantity = quantity;
  c.start = start;
  c.evaluate = [level](std::int64_t, std::int64_t count, double* out) {
    for (std::int64_t k = 0; k < count; ++k) out[k] = level;
  };
  return c;
}

}  // namespace boundcheck::sim
