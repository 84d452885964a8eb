#pragma once
// Bit-exact encodings of the values the SQLite store keeps in BLOB and TEXT
// columns. Doubles are 8-byte little-endian IEEE 754, whatever the host, so a
// database moves between machines unchanged.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/domain/gmm.h"

namespace boptgmm::sqlite {

using Bytes = std::vector<unsigned char>;

/// Appends `value` as 8 little-endian bytes.
void AppendDouble(Bytes& out, double value);
/// The double at `bytes[8 * index]`; the caller checked the size.
double DoubleAt(const unsigned char* bytes, std::size_t index);

Bytes EncodeVector(const Eigen::VectorXd& v);
/// nullopt when the size is not a multiple of 8.
std::optional<Eigen::VectorXd> DecodeVector(const unsigned char* bytes, std::size_t size);

/// Row-major entries; the shape is stored beside the blob.
Bytes EncodeMatrix(const Eigen::MatrixXd& m);
/// nullopt when the size is not rows · cols · 8.
std::optional<Eigen::MatrixXd> DecodeMatrix(const unsigned char* bytes, std::size_t size,
                                            std::int64_t rows, std::int64_t cols);

/// Weights (K), then each mean (K·D), then each covariance row-major (K·D·D),
/// with D = 2·state_dim; K and state_dim are stored beside the blob.
Bytes EncodePolicy(const Gmm& gmm);
/// @throws InvalidArgument when the size does not match K and state_dim or
///         the decoded mixture is not valid (the message says which).
Gmm DecodePolicy(const unsigned char* bytes, std::size_t size, std::int64_t components,
                 std::int64_t state_dim);

/// Decimal text of all 64 bits (SQLite's INTEGER is signed, so a seed at or
/// above 2^63 would read back negative in every tool that shows it).
std::string SeedToText(std::uint64_t seed);
/// nullopt unless `text` is a decimal number in [0, 2^64).
std::optional<std::uint64_t> SeedFromText(std::string_view text);

}  // namespace boptgmm::sqlite
