#pragma once
/// @file
/// Exact comparison and hashing of floating-point values by their bits: the
/// one place the project decides that two results are "the same" (resume
/// checks, duplicate proposals, fingerprints of models and demonstrations).
///
/// Bit equality is stricter than ==: −0.0 differs from 0.0 and a NaN equals
/// a NaN with the same payload, which is what reproducibility means here.

#include <cstddef>
#include <cstdint>
#include <string>

#include <Eigen/Core>

namespace boptgmm {

class Gmm;

/// True when `a` and `b` have the same bits.
bool BitEqual(double a, double b);

/// True when `a` and `b` have the same shape and every entry has the same
/// bits. Empty arrays of the same shape are equal (no pointer is touched).
/// Works on any expression (a row, a transposed block) without a copy.
template <typename A, typename B>
bool BitEqual(const Eigen::DenseBase<A>& a, const Eigen::DenseBase<B>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index c = 0; c < a.cols(); ++c) {
    for (Eigen::Index r = 0; r < a.rows(); ++r) {
      if (!BitEqual(static_cast<double>(a.coeff(r, c)), static_cast<double>(b.coeff(r, c)))) {
        return false;
      }
    }
  }
  return true;
}

/// True when both mixtures have the same dimensions and bit-equal weights,
/// means and covariances.
bool BitEqual(const Gmm& a, const Gmm& b);

/// 64-bit FNV-1a over bytes, fed piece by piece. Not cryptographic: it tells
/// apart results that differ by accident, which is all a fingerprint here
/// needs.
class Fnv1a {
 public:
  /// Adds `size` bytes at `data` (nothing when size is 0).
  Fnv1a& Add(const void* data, std::size_t size);
  /// Adds every entry's bits, column by column (storage order of a
  /// column-major matrix).
  template <typename Derived>
  Fnv1a& Add(const Eigen::DenseBase<Derived>& values) {
    for (Eigen::Index c = 0; c < values.cols(); ++c) {
      for (Eigen::Index r = 0; r < values.rows(); ++r) {
        const double value = values.coeff(r, c);
        Add(&value, sizeof value);
      }
    }
    return *this;
  }
  /// Adds a mixture's weights, then each component's mean and covariance.
  Fnv1a& Add(const Gmm& gmm);

  std::uint64_t value() const { return hash_; }
  /// The value as lower-case hex without leading zeros ("cbf29ce484222325").
  std::string Hex() const;

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace boptgmm
