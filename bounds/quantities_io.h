#pragma once
// Presentation of bounds::Quantities: one descriptor per quantity (its JSON key,
// symbol, paper label, format and why it can be undefined) drives the JSON of
// `boundcheck bounds --json`, the text table of `boundcheck bounds` and the
// constants table of the certify report. Add a quantity to Quantities, then one
// row to the table in quantities_io.cc: the three outputs follow.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include <nlohmann/json.hpp>

#include "bounds/quantities.h"
#include "lib/problem.h"

namespace boundcheck::bounds {

// One value of a quantity: undefined (monostate), a real, an integer, a flag or text.
using QuantityValue = std::variant<std::monostate, double, std::int64_t, std::uint64_t, bool,
                                   std::string>;

enum class QuantityFormat {
  kReal,     // a double: JSON number, null when not finite
  kInteger,  // exact integer (64-bit)
  kFlag,     // yes / no
  kText,     // a method name or an exact decimal
};

// Where a quantity sits: the plant's constants, the ones that follow from the BMSB
// constants (written again for the certified alternative), or a design query.
enum class QuantityGroup { kConstant, kDownstream, kDesignQuery };

struct QuantityDescriptor {
  std::string_view key;        // key in `quantities` of ToJson (a contract, see README)
  std::string_view symbol;     // as the paper writes it (Unicode)
  std::string_view label;      // paper label (with the errata applied), e.g. "def:q_7 (E2)"
  QuantityFormat format;
  QuantityGroup group;
  std::string_view when_null;  // why the value can be undefined; empty: it always is defined
  QuantityValue (*value)(const Quantities&);
};

// Every quantity, in the order of the tables. Keys are unique.
std::span<const QuantityDescriptor> QuantityDescriptors();
// The row whose JSON key is `key`; nullptr when none is.
const QuantityDescriptor* FindQuantityDescriptor(std::string_view key);

// The JSON of one value (null for undefined or non-finite values).
nlohmann::json ToJson(const QuantityValue& value);

// `boundcheck bounds --json`: keys `quantities`, `printed`, `bmsb`, `assumptions`,
// `errata`, ... (a contract, see README). What QuantitiesOptions did not ask for
// (Quantities::not_computed) keeps its keys with null values, and `not_computed` maps
// the JSON pointer of each ("/quantities/epsilon_min_sup_bound",
// "/bmsb/certified_alternative") to why; that key is absent when everything was
// computed. Does not throw.
nlohmann::json ToJson(const Quantities& q, const Problem& problem);

// A readable table of the same: every descriptor with its symbol, label and value
// ("—" and the reason when undefined). Does not throw.
std::string ToTable(const Quantities& q, const Problem& problem);

}  // namespace boundcheck::bounds
