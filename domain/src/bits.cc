#include "boptgmm/domain/bits.h"

#include <cstring>

#include "boptgmm/domain/gmm.h"

namespace boptgmm {

bool BitEqual(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

bool BitEqual(const Gmm& a, const Gmm& b) {
  if (a.num_components() != b.num_components() || a.state_dim() != b.state_dim()) return false;
  if (!BitEqual(a.weights(), b.weights())) return false;
  for (std::size_t k = 0; k < static_cast<std::size_t>(a.num_components()); ++k) {
    if (!BitEqual(a.means()[k], b.means()[k]) || !BitEqual(a.covariances()[k], b.covariances()[k])) {
      return false;
    }
  }
  return true;
}

Fnv1a& Fnv1a::Add(const void* data, std::size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    hash_ ^= bytes[i];
    hash_ *= 0x100000001b3ULL;
  }
  return *this;
}

Fnv1a& Fnv1a::Add(const Gmm& gmm) {
  Add(gmm.weights());
  for (std::size_t k = 0; k < static_cast<std::size_t>(gmm.num_components()); ++k) {
    Add(gmm.means()[k]);
    Add(gmm.covariances()[k]);
  }
  return *this;
}

std::string Fnv1a::Hex() const {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string text;
  std::uint64_t rest = hash_;
  do {
    text.insert(text.begin(), kDigits[rest & 0xf]);
    rest >>= 4;
  } while (rest != 0);
  return text;
}

}  // namespace boptgmm
