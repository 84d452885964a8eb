#include "boptgmm/application/inspect_policy.h"

#include <utility>

namespace boptgmm {

PolicyInspection InspectPolicy::Run() {
  PolicyDocument document = store_.Load();
  const GmrPolicy policy(document.gmm);
  StabilityReport stability = AnalyzeStability(policy);
  return PolicyInspection{std::move(document), std::move(stability)};
}

}  // namespace boptgmm
