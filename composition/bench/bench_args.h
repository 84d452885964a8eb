#pragma once
// Flag-value parsing shared by the benchmark commands.

#include <cstdlib>

namespace boptgmm::bench {

/// Parses a whole decimal integer in [minimum, maximum] into *out; false
/// (and *out unchanged) for anything else.
inline bool ParseInt(const char* text, int minimum, int maximum, int* out) {
  char* end = nullptr;
  const long value = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || value < minimum || value > maximum) return false;
  *out = static_cast<int>(value);
  return true;
}

}  // namespace boptgmm::bench
