#pragma once
/// @file
/// Use-case: fit a GMM policy to demonstrations and store it.

#include <cstdint>
#include <string>

#include "boptgmm/application/ports/demo_source.h"
#include "boptgmm/application/ports/policy_store.h"
#include "boptgmm/domain/demonstration.h"
#include "boptgmm/domain/em.h"

namespace boptgmm {

/// Settings of one fit.
struct FitPolicyOptions {
  EmOptions em;
  TrainingRowOptions training_rows;
  /// Seed of the random engine that drives EM's initialisation.
  std::uint64_t seed = 0;

  /// True when every field is in range; otherwise writes why into *error.
  bool IsValid(std::string* error) const { return em.IsValid(error); }
};

/// What a fit produced: the stored document (its fit record holds the
/// EmSummary).
struct FitPolicyResult {
  PolicyDocument document;
  const EmSummary& summary() const { return document.fit.summary; }
};

/// Loads demonstrations, builds training rows [s, ṡ], fits a Gmm by EM and
/// saves the resulting PolicyDocument. Holds references to its ports, which
/// must outlive it. Same options and demonstrations give a bit-identical
/// policy.
class FitPolicy {
 public:
  FitPolicy(DemoSource& demos, PolicyStore& store) : demos_(demos), store_(store) {}

  /// Runs the fit.
  /// @param provenance the caller's facts (software version, time, command);
  ///        demo_file and seed are filled in here from the source and options.
  /// @throws InvalidArgument for invalid options (before anything is loaded),
  ///         or when the demonstrations give fewer rows than components.
  /// @throws NumericalError "<demo source>: ..." when EM fails on degenerate
  ///         data (the source as its Describe() names it, e.g. the CSV path).
  /// @throws ExternalError from the ports.
  FitPolicyResult Run(const FitPolicyOptions& options, Provenance provenance);

 private:
  DemoSource& demos_;
  PolicyStore& store_;
};

}  // namespace boptgmm
