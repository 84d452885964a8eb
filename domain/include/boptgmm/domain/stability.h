#pragma once
/// @file
/// The SEDS / LPV-DS sufficient condition for convergence to an attractor.

#include <string>
#include <vector>

#include "boptgmm/domain/gmr.h"

namespace boptgmm {

/// Stability of one component's linear system A_k s + b_k.
struct ComponentStability {
  /// Largest eigenvalue of the symmetric A_k + A_kᵀ.
  double max_symmetric_eigenvalue = 0.0;
  /// max_symmetric_eigenvalue < 0, i.e. A_k + A_kᵀ ≺ 0.
  bool negative_definite = false;
  /// π_k > 0. A weight-0 component never receives responsibility, so it is
  /// reported but does not count towards all_negative_definite.
  bool active = true;
};

/// Whether every component satisfies A_k + A_kᵀ ≺ 0. Together with a shared
/// attractor s* (b_k = −A_k s* for all k, as SEDS enforces) the quadratic
/// Lyapunov function |s − s*|² then proves convergence; without a shared
/// attractor it still means every component's flow is contracting.
/// Optimised updates can break this silently, so the CLI reports it.
struct StabilityReport {
  /// One entry per component k of the Gmm, in order.
  std::vector<ComponentStability> components;
  /// Every active component is negative definite.
  bool all_negative_definite = false;
  /// One summary line, then one line per component.
  std::string Report() const;
};

/// Eigenvalues of A_k + A_kᵀ per component (symmetric eigensolver). Never throws
/// for a constructed policy.
StabilityReport AnalyzeStability(const GmrPolicy& policy);

}  // namespace boptgmm
