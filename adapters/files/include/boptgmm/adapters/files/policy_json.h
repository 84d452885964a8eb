#pragma once
/// @file
/// Policy documents as JSON (docs/file-formats.md): `"format":
/// "bopt-gmm-policy"`, `"version": 1`, `"state_dim"`, `"weights"` (K),
/// `"means"` (K × 2|S|), `"covariances"` (K × 2|S| × 2|S|) in [s, ṡ] order,
/// `"fit"` and `"provenance"`.

#include <filesystem>
#include <memory>

#include "boptgmm/application/ports/policy_store.h"

namespace boptgmm {

struct JsonPolicyStoreConfig {
  /// The policy file.
  std::filesystem::path path;
};

/// A PolicyStore keeping one document in a JSON file. Save() writes with
/// WriteFileAtomically (infrastructure/atomic_file.h: temporary file in the
/// same directory, fsync, rename) so a crash never leaves a half-written
/// policy; numbers are written so that they read back bit for bit. Load()
/// throws FileAccessError when the file cannot be read and FileFormatError
/// naming the byte offset, line and column of a control byte (NUL, ...),
/// the line and column of a syntax error, or
/// the JSON path (e.g. `covariances[2][1][4]`) of a wrong format/version, a
/// missing key, a wrong shape, a non-number or a non-finite number, or the
/// reason the mixture is invalid (validated with
/// CovarianceRequirement::kRegression).
std::unique_ptr<PolicyStore> MakeJsonPolicyStore(JsonPolicyStoreConfig config);

}  // namespace boptgmm
