#include "boptgmm/domain/random.h"

#include <cmath>

namespace boptgmm {

double StandardNormal(RandomEngine& rng) {
  // Polar method; the second variate is discarded so each call consumes a
  // self-contained, order-independent run of the engine.
  while (true) {
    const double u = 2.0 * UniformUnit(rng) - 1.0;
    const double v = 2.0 * UniformUnit(rng) - 1.0;
    const double s = u * u + v * v;
    if (s > 0.0 && s < 1.0) return u * std::sqrt(-2.0 * std::log(s) / s);
  }
}

std::uint64_t DeriveSeed(std::uint64_t base_seed, std::uint64_t stream) {
  std::uint64_t z = base_seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace boptgmm
