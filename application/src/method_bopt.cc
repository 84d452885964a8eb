// The paper's method: Bayesian optimisation over an update space of the base
// GMM. Each trial applies one proposal to the base (updates never
// accumulate), runs the trial's episodes and tells the cost; every move of
// the optimiser's recommendation is deep-evaluated.

#include <string>

#include "boptgmm/application/run_method.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/optimizer/optimizer.h"
#include "boptgmm/domain/optimizer/search_space.h"
#include "boptgmm/domain/update_space.h"
#include "run_methods.h"

namespace boptgmm {
namespace {

class BayesianMethod final : public RunMethod {
 public:
  bool NeedsDemonstrations() const override { return false; }

  void Validate(const OptimizeSettings& settings, const Gmm& base) const override {
    (void)UpdateSpace(base, settings.update);  // throws InvalidArgument
  }

  bool Drive(RunSteps& steps) const override {
    const OptimizeSettings& settings = steps.settings();
    const UpdateSpace space(steps.base_policy(), settings.update);
    OptimizerOptions options;
    options.budget = settings.max_trials();
    options.strategy = settings.strategy;
    options.recommendation.cost_scale = 1.0;
    options.recommendation.episodes_per_trial = settings.episodes_per_trial;
    options.recommendation.confidence = settings.recommendation_confidence;
    options.recommendation.prior_strength = settings.recommendation_prior_strength;
    Optimizer optimizer(SearchSpace::FromUpdateSpace(space), options,
                        OptimizerSeed(settings.seed));
    // An update space where nearly everything is invalid would otherwise
    // loop without spending the episode budget.
    const int max_invalid = 10 * settings.max_trials() + 100;
    int invalid = 0;
    int complete = 0;
    for (int number = 0; complete < settings.max_trials(); ++number) {
      if (steps.ShouldStop()) return steps.TargetReached();
      const auto ask_begin = steps.Now();
      const Proposal proposal = optimizer.Ask();
      const UpdateResult updated = space.Apply(proposal.x);
      steps.AddMethodTime(steps.Now() - ask_begin);
      if (!updated.valid()) {
        steps.RejectTrial(number, proposal.x, updated.invalid_reason);
        optimizer.TellFailed(proposal.id);
        if (++invalid > max_invalid) {
          throw InvalidArgument("run '" + steps.run() + "': " + std::to_string(invalid) +
                                " invalid updates; the update space's bounds are too wide");
        }
        continue;
      }
      const std::optional<TrialResult> trial =
          steps.RunTrial(number, proposal.x, "", *updated.gmm, EpisodeRecording::kOutcomeOnly);
      if (!trial) return false;
      ++complete;
      const auto tell_begin = steps.Now();
      const TellResult told = trial->verdict.fate == TrialFate::kScored
                                  ? optimizer.Tell(proposal.id, trial->verdict.cost)
                                  : optimizer.TellFailed(proposal.id);
      steps.AddMethodTime(steps.Now() - tell_begin);
      if (told.recommendation_changed) {
        const UpdateResult incumbent = space.Apply(told.recommendation.x);
        if (!incumbent.valid()) steps.Mismatch("the recommendation is an invalid update");
        if (!steps.Evaluate(number, told.recommendation.x, *incumbent.gmm)) return false;
      }
    }
    return true;
  }

  Gmm PolicyOf(const RunHistory& history, const EvaluationRecord& evaluation,
               const std::vector<Demonstration>& /*demonstrations*/,
               std::chrono::duration<double> /*control_period*/) const override {
    const RunDefinition& run = history.run.definition;
    const OptimizeSettings settings = SettingsFromConfiguration(run.configuration);
    UpdateResult updated = UpdateSpace(*run.base_policy, settings.update).Apply(evaluation.update);
    if (!updated.valid()) {
      throw InvalidArgument("run '" + run.name + "' evaluation " +
                            std::to_string(evaluation.number) +
                            ": the stored update is invalid: " + updated.invalid_reason);
    }
    return std::move(*updated.gmm);
  }
};

}  // namespace

const RunMethod& BayesianOptimizationMethod() {
  static const BayesianMethod method;
  return method;
}

}  // namespace boptgmm
