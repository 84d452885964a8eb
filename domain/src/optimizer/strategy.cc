#include "boptgmm/domain/optimizer/strategy.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "boptgmm/domain/errors.h"

namespace boptgmm {

const char* ToString(ProposalOrigin origin) {
  switch (origin) {
    case ProposalOrigin::kDefaultPoint: return "default";
    case ProposalOrigin::kInitialDesign: return "design";
    case ProposalOrigin::kAcquisition: return "acquisition";
    case ProposalOrigin::kTrustRegion: return "trust-region";
    case ProposalOrigin::kRandomInterleaved: return "interleaved";
    case ProposalOrigin::kRandom: return "random";
    case ProposalOrigin::kReevaluation: return "reevaluation";
  }
  return "unknown";
}

bool InitialDesignOptions::IsValid(std::string* error) const {
  std::ostringstream message;
  if (size < -1) message << "size " << size << " < -1; ";
  if (per_dimension < 1) message << "per_dimension " << per_dimension << " < 1; ";
  if (!(max_ratio > 0.0 && max_ratio <= 1.0)) {
    message << "max_ratio " << max_ratio << " is not in (0, 1]; ";
  }
  const std::string text = message.str();
  if (error != nullptr) *error = text;
  return text.empty();
}

int InitialDesignSize(const InitialDesignOptions& options, int dims, int budget) {
  std::string error;
  if (!options.IsValid(&error)) throw InvalidArgument("InitialDesignOptions: " + error);
  if (dims < 1 || budget < 1) {
    std::ostringstream message;
    message << "InitialDesignSize: dims " << dims << " and budget " << budget
            << " must both be >= 1";
    throw InvalidArgument(message.str());
  }
  if (options.size >= 0) return options.size;
  // SMAC: int(max(1, min(n_per_hp·D, max_ratio·n_trials))).
  const double by_dims = static_cast<double>(options.per_dimension) * dims;
  const double by_budget = options.max_ratio * budget;
  return static_cast<int>(std::max(1.0, std::min(by_dims, by_budget)));
}

bool TrustRegionOptions::IsValid(std::string* error) const {
  std::ostringstream message;
  if (!(share >= 0.0 && share <= 1.0)) message << "share " << share << " is not in [0, 1]; ";
  if (!(min_length > 0.0 && min_length <= initial_length && initial_length <= max_length &&
        std::isfinite(max_length))) {
    message << "lengths (min " << min_length << ", initial " << initial_length << ", max "
            << max_length << ") are not 0 < min <= initial <= max < inf; ";
  }
  if (success_tolerance < 1) message << "success_tolerance " << success_tolerance << " < 1; ";
  if (failure_tolerance < 0) message << "failure_tolerance " << failure_tolerance << " < 0; ";
  if (!(improvement_threshold >= 0.0)) {
    message << "improvement_threshold " << improvement_threshold << " < 0; ";
  }
  if (num_candidates < 1) message << "num_candidates " << num_candidates << " < 1; ";
  if (!(perturbed_dimensions > 0.0)) {
    message << "perturbed_dimensions " << perturbed_dimensions << " is not positive; ";
  }
  if (local_search_starts < 0 || local_search_starts > num_candidates) {
    message << "local_search_starts " << local_search_starts << " is not in [0, num_candidates]; ";
  }
  std::string gp_error;
  if (!gp.IsValid(&gp_error)) message << "gp: " << gp_error;
  const std::string text = message.str();
  if (error != nullptr) *error = text;
  return text.empty();
}

bool SmacStrategyOptions::IsValid(std::string* error) const {
  std::string part;
  std::ostringstream message;
  if (!initial_design.IsValid(&part)) message << "initial_design: " << part;
  if (!maximizer.IsValid(&part)) message << "maximizer: " << part;
  if (!trust_region.IsValid(&part)) message << "trust_region: " << part;
  if (starts_by_score < 0) message << "starts_by_score " << starts_by_score << " < 0; ";
  if (starts_by_cost < 0) message << "starts_by_cost " << starts_by_cost << " < 0; ";
  if (!(random_probability >= 0.0 && random_probability <= 1.0)) {
    message << "random_probability " << random_probability << " is not in [0, 1]; ";
  }
  const std::string text = message.str();
  if (error != nullptr) *error = text;
  return text.empty();
}

}  // namespace boptgmm
