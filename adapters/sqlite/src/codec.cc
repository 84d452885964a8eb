#include "codec.h"

#include <bit>
#include <charconv>
#include <string>

#include "boptgmm/domain/errors.h"

namespace boptgmm::sqlite {

void AppendDouble(Bytes& out, double value) {
  const auto bits = std::bit_cast<std::uint64_t>(value);
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<unsigned char>(bits >> (8 * b)));
}

double DoubleAt(const unsigned char* bytes, std::size_t index) {
  std::uint64_t bits = 0;
  for (int b = 0; b < 8; ++b) {
    bits |= static_cast<std::uint64_t>(bytes[8 * index + static_cast<std::size_t>(b)]) << (8 * b);
  }
  return std::bit_cast<double>(bits);
}

Bytes EncodeVector(const Eigen::VectorXd& v) {
  Bytes out;
  out.reserve(static_cast<std::size_t>(v.size()) * 8);
  for (Eigen::Index i = 0; i < v.size(); ++i) AppendDouble(out, v(i));
  return out;
}

std::optional<Eigen::VectorXd> DecodeVector(const unsigned char* bytes, std::size_t size) {
  if (size % 8 != 0) return std::nullopt;
  Eigen::VectorXd v(static_cast<Eigen::Index>(size / 8));
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = DoubleAt(bytes, static_cast<std::size_t>(i));
  return v;
}

Bytes EncodeMatrix(const Eigen::MatrixXd& m) {
  Bytes out;
  out.reserve(static_cast<std::size_t>(m.size()) * 8);
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) AppendDouble(out, m(r, c));
  }
  return out;
}

std::optional<Eigen::MatrixXd> DecodeMatrix(const unsigned char* bytes, std::size_t size,
                                            std::int64_t rows, std::int64_t cols) {
  // Bounded before multiplying so a corrupt shape cannot overflow.
  if (rows < 0 || cols < 0 || rows > (1 << 30) || cols > (1 << 30)) return std::nullopt;
  if (static_cast<std::uint64_t>(rows) * static_cast<std::uint64_t>(cols) * 8 != size) {
    return std::nullopt;
  }
  Eigen::MatrixXd m(rows, cols);
  std::size_t i = 0;
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) m(r, c) = DoubleAt(bytes, i++);
  }
  return m;
}

Bytes EncodePolicy(const Gmm& gmm) {
  Bytes out;
  out.reserve(static_cast<std::size_t>(gmm.num_components()) *
              static_cast<std::size_t>(1 + gmm.joint_dim() + gmm.joint_dim() * gmm.joint_dim()) *
              8);
  for (Eigen::Index k = 0; k < gmm.weights().size(); ++k) AppendDouble(out, gmm.weights()(k));
  for (const Eigen::VectorXd& mean : gmm.means()) {
    for (Eigen::Index i = 0; i < mean.size(); ++i) AppendDouble(out, mean(i));
  }
  for (const Eigen::MatrixXd& cov : gmm.covariances()) {
    const Bytes block = EncodeMatrix(cov);
    out.insert(out.end(), block.begin(), block.end());
  }
  return out;
}

Gmm DecodePolicy(const unsigned char* bytes, std::size_t size, std::int64_t components,
                 std::int64_t state_dim) {
  if (components < 1 || components > 100000 || state_dim < 1 || state_dim > 1000) {
    throw InvalidArgument("policy has " + std::to_string(components) + " components of state_dim " +
                          std::to_string(state_dim));
  }
  const auto k_count = static_cast<std::size_t>(components);
  const auto d = static_cast<std::size_t>(2 * state_dim);
  const std::size_t expected = k_count * (1 + d + d * d) * 8;
  if (size != expected) {
    throw InvalidArgument("policy blob has " + std::to_string(size) + " bytes, expected " +
                          std::to_string(expected) + " for " + std::to_string(components) +
                          " components of state_dim " + std::to_string(state_dim));
  }
  std::size_t i = 0;
  Eigen::VectorXd weights(components);
  for (Eigen::Index k = 0; k < components; ++k) weights(k) = DoubleAt(bytes, i++);
  std::vector<Eigen::VectorXd> means(k_count, Eigen::VectorXd(static_cast<Eigen::Index>(d)));
  for (Eigen::VectorXd& mean : means) {
    for (Eigen::Index j = 0; j < mean.size(); ++j) mean(j) = DoubleAt(bytes, i++);
  }
  const auto n = static_cast<Eigen::Index>(d);
  std::vector<Eigen::MatrixXd> covariances(k_count, Eigen::MatrixXd(n, n));
  for (Eigen::MatrixXd& cov : covariances) {
    for (Eigen::Index r = 0; r < n; ++r) {
      for (Eigen::Index c = 0; c < n; ++c) cov(r, c) = DoubleAt(bytes, i++);
    }
  }
  // kRegression accepts every mixture CreateRun accepted; Gmm recomputes
  // joint_positive_definite() from the entries, so it reads back as stored.
  return Gmm(std::move(weights), std::move(means), std::move(covariances),
             static_cast<int>(state_dim), CovarianceRequirement::kRegression);
}

std::string SeedToText(std::uint64_t seed) { return std::to_string(seed); }

std::optional<std::uint64_t> SeedFromText(std::string_view text) {
  if (text.empty() || text.size() > 20) return std::nullopt;
  for (const char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
  }
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

}  // namespace boptgmm::sqlite
