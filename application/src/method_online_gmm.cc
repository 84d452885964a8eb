// The paper's naive baseline, online GMM: after each batch of episodes,
// refit the GMM by EM on the demonstrations plus every successful rollout so
// far; deep-evaluate the current model every few batches.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "boptgmm/application/run_method.h"
#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/gmr.h"
#include "boptgmm/domain/random.h"
#include "run_methods.h"

namespace boptgmm {
namespace {

// Appends the successful rollouts among `episodes`, run by `policy`, as
// demonstrations built as recorded demonstrations are (ToDemonstrations):
// every sample but the final one, with the velocity the policy commanded
// there. The command is recomputed through the same controller, so it is
// bit-identical to the one sent, and only positions need storing.
void AppendRollouts(const std::vector<const EpisodeRecord*>& episodes, const Gmm& policy,
                    double period, std::vector<Demonstration>* rollouts) {
  std::optional<GmrController> controller;  // compiled once, if any episode is kept
  for (const EpisodeRecord* episode : episodes) {
    if (!episode->success() || episode->positions.rows() < 3) continue;
    if (!controller) controller.emplace(GmrPolicy(policy));
    const Eigen::MatrixXd& positions = episode->positions;
    const Eigen::Index n = positions.rows() - 1;
    Demonstration demo;
    demo.times = Eigen::VectorXd::LinSpaced(n, 0.0, period * static_cast<double>(n - 1));
    demo.positions = positions.topRows(n);
    Eigen::MatrixXd velocities(n, 3);
    Observation observation;
    for (Eigen::Index i = 0; i < n; ++i) {
      observation.p_object_ee = positions.row(i).transpose();
      velocities.row(i) = controller->Command(observation).transpose();
    }
    demo.velocities = std::move(velocities);
    rollouts->push_back(std::move(demo));
  }
}

// The refit after batch `batch`: EM on the demonstrations plus the
// successful rollouts so far, seeded by RefitSeed; nullopt when EM fails
// numerically (the run then keeps its current model).
std::optional<Gmm> Refit(const OptimizeSettings& settings, int state_dim,
                         const std::vector<Demonstration>& demos,
                         const std::vector<Demonstration>& rollouts, int batch) {
  std::vector<Demonstration> data = demos;
  data.insert(data.end(), rollouts.begin(), rollouts.end());
  try {
    RandomEngine rng(RefitSeed(settings.seed, batch));
    return FitGmm(BuildTrainingRows(data, settings.refit_rows), state_dim, settings.refit_em, rng)
        .gmm;
  } catch (const NumericalError&) {
    return std::nullopt;
  }
}

// Identifies the model a batch ran, so a resume can tell that it rebuilt the
// same one (stored as the trial's note).
std::string ModelNote(const Gmm& model) { return "model " + Fnv1a().Add(model).Hex(); }

class OnlineGmm final : public RunMethod {
 public:
  bool NeedsDemonstrations() const override { return true; }

  void Validate(const OptimizeSettings& /*settings*/, const Gmm& /*base*/) const override {}

  bool Drive(RunSteps& steps) const override {
    const OptimizeSettings& settings = steps.settings();
    const double period = steps.environment().control_period.count();
    Gmm model = steps.base_policy();
    std::vector<Demonstration> rollouts;
    for (int batch = 0; batch < settings.max_trials(); ++batch) {
      if (steps.ShouldStop()) return steps.TargetReached();
      const std::optional<TrialResult> trial =
          steps.RunTrial(batch, Eigen::VectorXd(), ModelNote(model), model,
                         EpisodeRecording::kSuccessfulPositions);
      if (!trial) return false;
      std::vector<const EpisodeRecord*> episodes;
      for (const EpisodeRecord& episode : trial->episodes) episodes.push_back(&episode);
      AppendRollouts(episodes, model, period, &rollouts);
      const auto begin = steps.Now();
      if (std::optional<Gmm> refit = Refit(settings, steps.base_policy().state_dim(),
                                           steps.demonstrations(), rollouts, batch)) {
        model = std::move(*refit);
      }
      steps.AddMethodTime(steps.Now() - begin);
      const bool last = batch + 1 == settings.max_trials();
      if ((batch + 1) % settings.online_eval_interval == 0 || last) {
        if (!steps.Evaluate(batch, Eigen::VectorXd(), model)) return false;
      }
    }
    return true;
  }

  // Replays the batches: each rollout's velocities come from the model that
  // ran it, and a failed refit keeps the previous model, as in the run.
  Gmm PolicyOf(const RunHistory& history, const EvaluationRecord& evaluation,
               const std::vector<Demonstration>& demonstrations,
               std::chrono::duration<double> control_period) const override {
    const RunDefinition& run = history.run.definition;
    const OptimizeSettings settings = SettingsFromConfiguration(run.configuration);
    const double period = control_period.count();
    Gmm model = *run.base_policy;
    std::vector<Demonstration> rollouts;
    std::size_t next = 0;
    for (int batch = 0; batch <= evaluation.trial; ++batch) {
      std::vector<const EpisodeRecord*> episodes;
      for (; next < history.episodes.size(); ++next) {
        const EpisodeRecord& episode = history.episodes[next];
        if (episode.set != EpisodeSet::kTraining || episode.owner > batch) break;
        episodes.push_back(&episode);
      }
      AppendRollouts(episodes, model, period, &rollouts);
      if (std::optional<Gmm> refit =
              Refit(settings, run.base_policy->state_dim(), demonstrations, rollouts, batch)) {
        model = std::move(*refit);
      }
    }
    return model;
  }
};

}  // namespace

const RunMethod& OnlineGmmMethod() {
  static const OnlineGmm method;
  return method;
}

}  // namespace boptgmm
