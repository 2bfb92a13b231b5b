#pragma once
// JSON text that boundcheck reads back from files it may not have written
// itself (../shared/design/trust-boundaries.md, "Reading"): a shard file's
// options and its checks' results (app/shard/shard_file.h), a report folder's
// results.json read by `summary` (app/report/summary_page_input.h). The JSON plant
// reader (lib/plant_source.h) keeps the same limits (one depth, one size) but
// builds the plant's TOML table as it reads, so that its messages name the key.
//
// The limits are checked before the parser allocates or recurses: the size (at
// most max_bytes), the nesting depth (at most kMaxJsonDepth arrays or objects
// inside each other, counted on the bytes, outside strings, before parsing);
// then, while parsing, no key may appear twice in one object (nlohmann keeps
// the last silently) and every number must be finite (1e400 is refused).
// Every refusal is InputError "<where>: ... is ..., but must be ..." (exit 2).

#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "lib/plant_file.h"  // kMaxPlantNesting, kMaxPlantFileBytes

namespace boundcheck {

inline constexpr int kMaxJsonDepth = kMaxPlantNesting;
inline constexpr std::size_t kMaxJsonBytes = kMaxPlantFileBytes;  // 16 MiB

// JSON allows no raw NUL byte (one in a string is written \u0000); nlohmann's reader
// takes one for the end of the input and would ignore everything after it. Throws
// InputError "<where>: the JSON text holds a NUL byte at offset N, ..." for the first.
// ParseUntrustedJson and the JSON plant reader (lib/plant_source.cc) both call it.
void RequireNoNulByte(std::string_view text, const std::string& where);

nlohmann::json ParseUntrustedJson(std::string_view text, const std::string& where,
                                  std::size_t max_bytes = kMaxJsonBytes);

}  // namespace boundcheck
