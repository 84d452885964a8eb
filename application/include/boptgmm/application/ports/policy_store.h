#pragma once
/// @file
/// The policy document (a Gmm with how it was made) and the port that keeps it.

#include <cstdint>
#include <string>

#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/gmm.h"

namespace boptgmm {

/// How the policy's mixture was fitted.
struct FitRecord {
  /// The EM settings used.
  EmOptions options;
  /// How velocities were estimated from the demonstrations.
  TrainingRowOptions training_rows;
  /// The outcome of the fit.
  EmSummary summary;
  /// Number of demonstrations and of training rows [s, ṡ] fitted.
  int num_demonstrations = 0;
  int num_samples = 0;
};

/// Where a policy came from, so a file can be traced to the run that made it.
struct Provenance {
  /// bopt-gmm's version, e.g. "0.1.0".
  std::string software_version;
  /// Creation time, ISO 8601 in UTC, e.g. "2024-05-01T12:00:00Z".
  std::string created_utc;
  /// The demonstration source (DemoSource::Describe()).
  std::string demo_file;
  /// The seed of the fit's random engine.
  std::uint64_t seed = 0;
  /// The command line that made the policy.
  std::string command;
};

/// Everything stored about one policy. The Gmm is over [s, ṡ].
struct PolicyDocument {
  Gmm gmm;
  FitRecord fit;
  Provenance provenance;
};

/// Keeps one policy document (a file, a database row). Not copyable or movable.
class PolicyStore {
 public:
  virtual ~PolicyStore() = default;
  PolicyStore(const PolicyStore&) = delete;
  PolicyStore& operator=(const PolicyStore&) = delete;
  PolicyStore(PolicyStore&&) = delete;
  PolicyStore& operator=(PolicyStore&&) = delete;

  /// Stores `document`, replacing any previous one. Either the whole new
  /// document is stored or the previous one is left as it was.
  /// @throws InvalidArgument when the fit record holds a non-finite number.
  /// @throws ExternalError (a subclass) when storing fails.
  void Save(const PolicyDocument& document) { DoSave(document); }

  /// The stored document. Its Gmm is validated with
  /// CovarianceRequirement::kRegression, so optimised policies whose joint
  /// covariances are indefinite still load.
  /// @throws ExternalError (a subclass) when nothing is stored, the store
  ///         cannot be read or its content is malformed.
  PolicyDocument Load() { return DoLoad(); }

  /// Where the document is kept, for messages.
  std::string Describe() const { return DoDescribe(); }

 protected:
  PolicyStore() = default;

 private:
  virtual void DoSave(const PolicyDocument& document) = 0;
  virtual PolicyDocument DoLoad() = 0;
  virtual std::string DoDescribe() const = 0;
};

}  // namespace boptgmm
