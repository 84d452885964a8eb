#pragma once
/// @file
/// The one random engine type used across the domain, and portable draws.
///
/// Randomness always enters an algorithm as an explicit RandomEngine& argument
/// (no global generator). std::mt19937_64's output sequence is fixed by the
/// C++ standard, but the standard distributions are not: their results differ
/// between standard libraries. The draws below are defined here (or by
/// Boost.Random, whose algorithms are fixed by its source), so a seed gives
/// the same numbers on every platform.

#include <cstdint>
#include <random>

namespace boptgmm {

/// The project's random engine. Seed it explicitly.
using RandomEngine = std::mt19937_64;

/// Uniform double in [0, 1) with 53 random bits.
inline double UniformUnit(RandomEngine& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// Uniform integer in [0, n) for n >= 1, without modulo bias (Lemire's method
/// would be faster; rejection keeps it obviously correct).
inline std::uint64_t UniformIndex(RandomEngine& rng, std::uint64_t n) {
  const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  std::uint64_t x = rng();
  while (x >= limit) x = rng();
  return x % n;
}

/// Standard normal draw (Marsaglia's polar method, fully specified here).
double StandardNormal(RandomEngine& rng);

/// Derives an independent stream's seed from a base seed and a stream index
/// (SplitMix64 finaliser), so that e.g. EM restart i or episode i gets its own
/// reproducible generator regardless of the order work is done in.
std::uint64_t DeriveSeed(std::uint64_t base_seed, std::uint64_t stream);

}  // namespace boptgmm
