#include "checks/random.h"

namespace boundcheck::checks {

std::uint64_t StreamSeed(std::uint64_t seed, std::string_view label, std::uint64_t index) {
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a of the label
  for (char c : label) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return SplitMix64(SplitMix64(seed ^ SplitMix64(h)) + index);
}

}  // namespace boundcheck::checks
