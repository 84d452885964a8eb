#include "boptgmm/domain/optimizer/sobol.h"

#include <array>
#include <bit>
#include <cstdint>
#include <string>
#include <vector>

#include <boost/random/sobol.hpp>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

// Output resolution: the top 53 binary digits of each coordinate, so that a
// coordinate converts to a double exactly.
constexpr int kDigits = 53;
constexpr int kDropBits = 64 - kDigits;

// A linear matrix scramble (lower-triangular over GF(2), unit diagonal) plus a
// digital shift for one coordinate. Output digit i (i = 0 is the most
// significant) is the parity of row i of L and the input digits 0..i, so the
// scramble maps each dyadic interval onto one of the same size and keeps the
// net property of the unscrambled points.
class DigitScramble {
 public:
  explicit DigitScramble(RandomEngine& rng) {
    // Draw L row by row: row i = the unit diagonal plus random bits at input
    // digits 0..i−1 (integer bits 63..64−i).
    std::array<std::uint64_t, kDigits> rows{};
    for (int i = 0; i < kDigits; ++i) {
      const std::uint64_t diagonal = std::uint64_t{1} << (63 - i);
      const std::uint64_t above = i == 0 ? 0 : ~((diagonal << 1) - 1);
      rows[i] = diagonal | (rng() & above);
    }
    // Store L by columns: the output is then the XOR of the columns of the
    // input's set digits, about half as many steps as one parity per row.
    for (int i = 0; i < kDigits; ++i) {
      for (int j = 0; j <= i; ++j) {
        if ((rows[i] >> (63 - j)) & 1) columns_[j] |= std::uint64_t{1} << (63 - i);
      }
    }
    shift_ = rng() >> kDropBits << kDropBits;
  }

  std::uint64_t Apply(std::uint64_t digits) const {
    std::uint64_t out = 0;
    for (std::uint64_t rest = digits >> kDropBits << kDropBits; rest != 0; rest &= rest - 1) {
      out ^= columns_[63 - std::countr_zero(rest)];
    }
    return out ^ shift_;
  }

 private:
  std::array<std::uint64_t, kDigits> columns_{};
  std::uint64_t shift_ = 0;
};

}  // namespace

Eigen::MatrixXd ScrambledSobol(int dims, int count, RandomEngine& rng) {
  constexpr int kMaxDims = static_cast<int>(boost::random::default_sobol_table::max_dimension);
  if (dims < 1 || dims > kMaxDims) {
    throw InvalidArgument("ScrambledSobol: dims = " + std::to_string(dims) +
                          " is outside [1, " + std::to_string(kMaxDims) + "]");
  }
  if (count < 0) {
    throw InvalidArgument("ScrambledSobol: count = " + std::to_string(count) + " is negative");
  }

  // Draw every scramble first so the engine is advanced by the same amount
  // whatever `count` is.
  std::vector<DigitScramble> scrambles;
  scrambles.reserve(static_cast<std::size_t>(dims));
  for (int d = 0; d < dims; ++d) scrambles.emplace_back(rng);

  Eigen::MatrixXd points(count, dims);
  if (count == 0) return points;

  // Boost's engine starts at the sequence's second point; the first is the
  // origin, and without it the first 2^m points would not form a (t, m, s)-net.
  for (int d = 0; d < dims; ++d) {
    points(0, d) = static_cast<double>(scrambles[d].Apply(0) >> kDropBits) * 0x1.0p-53;
  }
  boost::random::sobol engine(static_cast<std::size_t>(dims));
  for (int n = 1; n < count; ++n) {
    for (int d = 0; d < dims; ++d) {
      const std::uint64_t digits = engine();
      points(n, d) = static_cast<double>(scrambles[d].Apply(digits) >> kDropBits) * 0x1.0p-53;
    }
  }
  return points;
}

}  // namespace boptgmm
