#include "boptgmm/domain/optimizer/strategy.h"

#include <utility>

namespace boptgmm {
namespace {

// The baseline every model-based strategy must beat.
class RandomStrategy final : public Strategy {
 public:
  std::string name() const override { return "random"; }
  StrategyProposal Propose(const ProposalContext& context) const override {
    Eigen::VectorXd unit(context.space.dimension());
    for (Eigen::Index i = 0; i < unit.size(); ++i) unit[i] = UniformUnit(context.rng);
    return {std::move(unit), ProposalOrigin::kRandom};
  }
};

}  // namespace

std::shared_ptr<const Strategy> MakeRandomStrategy() {
  return std::make_shared<const RandomStrategy>();
}

}  // namespace boptgmm
