#pragma once
/// @file
/// Use-case: load a stored policy and analyse it.

#include "boptgmm/application/ports/policy_store.h"
#include "boptgmm/domain/stability.h"

namespace boptgmm {

/// A stored policy and what can be said about it.
struct PolicyInspection {
  PolicyDocument document;
  /// Whether every component's A_k + A_kᵀ is negative definite.
  StabilityReport stability;
};

/// Loads the policy from a store and reports its stability. Holds a reference
/// to the store, which must outlive it.
class InspectPolicy {
 public:
  explicit InspectPolicy(PolicyStore& store) : store_(store) {}

  /// @throws ExternalError from the store.
  /// @throws InvalidArgument when the policy cannot be compiled for GMR.
  PolicyInspection Run();

 private:
  PolicyStore& store_;
};

}  // namespace boptgmm
