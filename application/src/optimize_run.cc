#include "boptgmm/application/optimize_run.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <tuple>
#include <utility>

#include "boptgmm/application/episodes.h"
#include "boptgmm/domain/em.h"
#include "boptgmm/domain/gmr.h"
#include "boptgmm/domain/optimizer/optimizer.h"
#include "boptgmm/domain/optimizer/search_space.h"
#include "boptgmm/domain/random.h"
#include "boptgmm/domain/update_space.h"

namespace boptgmm {
namespace {

constexpr const char* kFingerprintKey = "online.demonstrations";

bool BitEqual(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

bool BitEqual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

bool BitEqual(const Gmm& a, const Gmm& b) {
  if (a.num_components() != b.num_components() || a.state_dim() != b.state_dim()) return false;
  if (!BitEqual(a.weights(), b.weights())) return false;
  for (int k = 0; k < a.num_components(); ++k) {
    if (!BitEqual(a.means()[static_cast<std::size_t>(k)], b.means()[static_cast<std::size_t>(k)]) ||
        !BitEqual(a.covariances()[static_cast<std::size_t>(k)],
                  b.covariances()[static_cast<std::size_t>(k)])) {
      return false;
    }
  }
  return true;
}

void Fnv(std::uint64_t& hash, const double* data, Eigen::Index count) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < sizeof(double) * static_cast<std::size_t>(count); ++i) {
    hash ^= bytes[i];
    hash *= 0x100000001b3ULL;
  }
}

double Rate(int successes, int episodes) {
  return episodes > 0 ? static_cast<double>(successes) / episodes : std::nan("");
}

// Which episodes of a trial count toward its cost: a simulation error is
// not the policy's failure, so it is left out of the rate.
struct TrialTally {
  int successes = 0;
  int counted = 0;
};

TrialTally Tally(const std::vector<EpisodeRecord>& records) {
  TrialTally tally;
  for (const EpisodeRecord& record : records) {
    if (record.reason == EpisodeStatus::kSimulationError) continue;
    ++tally.counted;
    if (record.success()) ++tally.successes;
  }
  return tally;
}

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

// The online-GMM refit after batch `batch`: EM on the demonstrations plus
// the successful rollouts so far, seeded by RefitSeed; nullopt when EM fails
// numerically.
std::optional<Gmm> RefitOnline(const OptimizeSettings& settings, int state_dim,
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

// Identifies the model a batch of the online-GMM baseline ran, so a resume
// can tell that it rebuilt the same one.
std::string ModelNote(const Gmm& model) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  Fnv(hash, model.weights().data(), model.weights().size());
  for (int k = 0; k < model.num_components(); ++k) {
    Fnv(hash, model.means()[static_cast<std::size_t>(k)].data(), model.joint_dim());
    Fnv(hash, model.covariances()[static_cast<std::size_t>(k)].data(),
        model.joint_dim() * model.joint_dim());
  }
  std::ostringstream out;
  out << "model " << std::hex << hash;
  return out.str();
}

// Carries one call's state through the run's step sequence.
class Driver {
 public:
  Driver(const OptimizePorts& ports, const RunRecord& record, RunHistory history,
         const std::vector<Demonstration>& demos, bool resumed)
      : ports_(ports),
        name_(record.definition.name),
        settings_(SettingsFromConfiguration(record.definition.configuration)),
        base_(*record.definition.base_policy),
        demos_(demos),
        history_(std::move(history)),
        earlier_seconds_(record.wall_seconds),
        start_(ports.clock.Monotonic()),
        environments_(static_cast<std::size_t>(ports.executor.num_workers())) {
    outcome_.run = name_;
    outcome_.resumed = resumed;
    for (EpisodeRecord& episode : history_.episodes) {
      if (episode.set == EpisodeSet::kTraining) ++training_episodes_;
      else ++evaluation_episodes_;
      const auto key = std::make_tuple(episode.set, episode.owner, episode.index);
      episodes_.emplace(key, std::move(episode));
    }
    history_.episodes.clear();
    stored_trials_ = static_cast<int>(history_.trials.size());
  }

  OptimizeOutcome Drive() {
    try {
      ports_.store.SetRunStatus(name_, RunStatus::kRunning, earlier_seconds_, "");
      Report(RunEvent::kStarted, RunPhase::kBaseEvaluation,
             std::string(outcome_.resumed ? "resuming" : "starting") + " run '" + name_ + "' (" +
                 settings_.task + ", " + ToString(settings_.method) + ")");
      bool finished = EnsureEvaluation(0, -1, Eigen::VectorXd(), base_);
      if (finished) {
        finished = settings_.method == OptimizationMethod::kBayesian ? DriveBayesian()
                                                                     : DriveOnline();
      }
      return Stop(finished);
    } catch (const std::exception& error) {
      // Best effort: the store may be what failed.
      try {
        ports_.store.SetRunStatus(name_, RunStatus::kInterrupted, WallSeconds(), error.what());
      } catch (...) {
      }
      throw;
    }
  }

 private:
  using EpisodeKey = std::tuple<EpisodeSet, int, int>;

  double WallSeconds() const {
    return earlier_seconds_ + (ports_.clock.Monotonic() - start_).count();
  }

  bool TargetReached() const {
    return settings_.target_success && outcome_.incumbent &&
           Rate(outcome_.incumbent->successes, outcome_.incumbent->episodes) >=
               *settings_.target_success;
  }

  const TrialRecord* StoredTrial(int number) const {
    const auto index = static_cast<std::size_t>(number);
    return index < history_.trials.size() ? &history_.trials[index] : nullptr;
  }

  const EvaluationRecord* StoredEvaluation(int number) const {
    const auto index = static_cast<std::size_t>(number);
    return index < history_.evaluations.size() ? &history_.evaluations[index] : nullptr;
  }

  [[noreturn]] void Mismatch(const std::string& what) const {
    throw RunMismatchError("run '" + name_ + "' in " + ports_.store.Describe() + ": " + what +
                           "; it was probably written by another bopt-gmm version, so it cannot "
                           "be continued bit-identically (start a new run)");
  }

  // Training episodes stored for trials before `trial`: the learning curve's
  // x at an evaluation started after trial − 1, independent of timing.
  int TrainingEpisodesBefore(int trial) const {
    int count = 0;
    for (const auto& [key, record] : episodes_) {
      if (std::get<0>(key) == EpisodeSet::kTraining && std::get<1>(key) < trial) ++count;
    }
    return count;
  }

  // Runs the owner's episodes that are not stored yet, storing each as it
  // ends. Returns every record of the owner in index order, or nullopt when
  // a stop request left some unrun.
  std::optional<std::vector<EpisodeRecord>> RunEpisodesOf(
      EpisodeSet set, int owner, const Gmm& policy, const std::vector<std::uint64_t>& seeds,
      bool keep_success_positions) {
    std::vector<int> missing;
    for (int i = 0; i < static_cast<int>(seeds.size()); ++i) {
      const auto it = episodes_.find({set, owner, i});
      if (it == episodes_.end()) {
        missing.push_back(i);
      } else if (it->second.seed != seeds[static_cast<std::size_t>(i)]) {
        Mismatch(std::string(ToString(set)) + " episode " + std::to_string(owner) + "/" +
                 std::to_string(i) + " has seed " + std::to_string(it->second.seed) +
                 ", expected " + std::to_string(seeds[static_cast<std::size_t>(i)]));
      }
    }
    if (!missing.empty()) {
      const GmrPolicy compiled(policy);
      std::vector<std::unique_ptr<EpisodeController>> controllers(environments_.size());
      const EpisodeOptions options{.record_trajectory = keep_success_positions};
      std::mutex mutex;
      ports_.executor.ForEach(static_cast<int>(missing.size()), [&](int task, int worker) {
        if (ports_.stop.requested()) return;
        auto& environment = environments_[static_cast<std::size_t>(worker)];
        auto& controller = controllers[static_cast<std::size_t>(worker)];
        if (!environment) environment = ports_.environments.Create();
        if (!controller) controller = std::make_unique<GmrController>(compiled);
        const int index = missing[static_cast<std::size_t>(task)];
        const std::uint64_t seed = seeds[static_cast<std::size_t>(index)];
        const auto begin = ports_.clock.Monotonic();
        EpisodeOutcome episode = RunEpisode(*environment, *controller, seed, options);
        EpisodeRecord record;
        record.set = set;
        record.owner = owner;
        record.index = index;
        record.seed = seed;
        record.reason = episode.reason;
        record.steps = episode.steps;
        record.final_progress = episode.final_progress;
        record.duration_seconds = (ports_.clock.Monotonic() - begin).count();
        record.message = episode.message;
        if (keep_success_positions && episode.success()) {
          record.positions.resize(static_cast<Eigen::Index>(episode.trajectory.size()), 3);
          for (std::size_t row = 0; row < episode.trajectory.size(); ++row) {
            record.positions.row(static_cast<Eigen::Index>(row)) =
                episode.trajectory[row].observation.p_object_ee.transpose();
          }
        }
        const std::lock_guard<std::mutex> lock(mutex);
        ports_.store.AddEpisode(name_, record);
        if (set == EpisodeSet::kTraining) ++training_episodes_;
        else ++evaluation_episodes_;
        ++outcome_.episodes_run;
        episodes_.emplace(EpisodeKey{set, owner, index}, std::move(record));
        Report(RunEvent::kEpisode, phase_, "");
      });
    }
    std::vector<EpisodeRecord> records;
    records.reserve(seeds.size());
    for (int i = 0; i < static_cast<int>(seeds.size()); ++i) {
      const auto it = episodes_.find({set, owner, i});
      if (it == episodes_.end()) return std::nullopt;
      records.push_back(it->second);
    }
    return records;
  }

  // Deep-evaluates `policy` as evaluation `number` (stored or new). False
  // when interrupted.
  bool EnsureEvaluation(int number, int trial, const Eigen::VectorXd& update, const Gmm& policy) {
    phase_ = number == 0 ? RunPhase::kBaseEvaluation : RunPhase::kIncumbentEvaluation;
    const EvaluationRecord* stored = StoredEvaluation(number);
    EvaluationRecord evaluation;
    if (stored != nullptr) {
      if (stored->trial != trial || !BitEqual(stored->update, update)) {
        Mismatch("stored evaluation " + std::to_string(number) + " is of trial " +
                 std::to_string(stored->trial) + ", this build evaluates trial " +
                 std::to_string(trial) + " there");
      }
      evaluation = *stored;
    } else {
      evaluation.number = number;
      evaluation.trial = trial;
      evaluation.update = update;
      evaluation.training_episodes = TrainingEpisodesBefore(trial + 1);
      evaluation.episodes = settings_.deep_eval_episodes;
      ports_.store.AddEvaluation(name_, evaluation);
    }
    evaluation_size_ = evaluation.episodes;
    std::vector<std::uint64_t> seeds(static_cast<std::size_t>(evaluation.episodes));
    for (int i = 0; i < evaluation.episodes; ++i) {
      seeds[static_cast<std::size_t>(i)] = HeldOutEpisodeSeed(settings_.seed, i);
    }
    const auto records = RunEpisodesOf(EpisodeSet::kEvaluation, number, policy, seeds, false);
    if (!records) return false;
    int successes = 0;
    for (const EpisodeRecord& record : *records) successes += record.success() ? 1 : 0;
    if (evaluation.status != EvaluationStatus::kComplete) {
      ports_.store.CompleteEvaluation(name_, number, successes);
      evaluation.status = EvaluationStatus::kComplete;
    }
    evaluation.successes = successes;
    (number == 0 ? outcome_.base : outcome_.incumbent) = evaluation;
    evaluation_size_ = 0;
    if (stored != nullptr && stored->status == EvaluationStatus::kComplete) {
      ++replayed_evaluations_;  // reported before; stay quiet on resume
      return true;
    }
    AnnounceReplay();
    std::ostringstream message;
    message << (number == 0 ? "base policy" : "incumbent of trial " + std::to_string(trial))
            << ": " << successes << "/" << evaluation.episodes << " held-out successes";
    Report(RunEvent::kEvaluation, phase_, message.str());
    return true;
  }

  // The trial's episodes and cost. False when interrupted; *tally_out gets
  // the counts.
  bool RunTrial(int number, const Gmm& policy, bool keep_positions, TrialTally* tally_out) {
    phase_ = RunPhase::kTraining;
    const TrialRecord* stored = StoredTrial(number);
    std::vector<std::uint64_t> seeds(static_cast<std::size_t>(settings_.episodes_per_trial));
    for (int i = 0; i < settings_.episodes_per_trial; ++i) {
      seeds[static_cast<std::size_t>(i)] = TrainingEpisodeSeed(settings_.seed, number, i);
    }
    const auto records = RunEpisodesOf(EpisodeSet::kTraining, number, policy, seeds, keep_positions);
    if (!records) return false;
    *tally_out = Tally(*records);
    const double cost = tally_out->counted > 0
                            ? 1.0 - static_cast<double>(tally_out->successes) / tally_out->counted
                            : 1.0;
    if (stored == nullptr || stored->status == TrialStatus::kPending) {
      ports_.store.CompleteTrial(name_, number, tally_out->successes, cost);
    }
    ++trials_;
    last_trial_success_ = Rate(tally_out->successes, tally_out->counted);
    if (keep_positions) {
      std::vector<const EpisodeRecord*> episodes;
      for (const EpisodeRecord& record : *records) episodes.push_back(&record);
      AppendRollouts(episodes, policy, ports_.environments.info().control_period.count(),
                     &rollouts_);
    }
    return true;
  }

  void StoreNewTrial(int number, const Eigen::VectorXd& update, TrialStatus status,
                     const std::string& message) {
    const TrialRecord* stored = StoredTrial(number);
    if (stored != nullptr) {
      if (!BitEqual(stored->update, update)) {
        Mismatch("stored trial " + std::to_string(number) +
                 " has another update vector than this build proposes");
      }
      if (settings_.method == OptimizationMethod::kOnlineGmm && stored->message != message) {
        Mismatch("stored batch " + std::to_string(number) + " ran " + stored->message +
                 ", this build's refit gives " + message);
      }
      if ((stored->status == TrialStatus::kInvalid) != (status == TrialStatus::kInvalid)) {
        Mismatch("stored trial " + std::to_string(number) + " is " +
                 std::string(ToString(stored->status)) + ", this build finds it " +
                 std::string(ToString(status)));
      }
      return;
    }
    TrialRecord trial;
    trial.number = number;
    trial.update = update;
    trial.status = status;
    trial.episodes = status == TrialStatus::kInvalid ? 0 : settings_.episodes_per_trial;
    trial.cost = status == TrialStatus::kInvalid ? 1.0 : std::nan("");
    trial.message = message;
    ports_.store.AddTrial(name_, trial);
    ++stored_trials_;
  }

  // After a resume, one line says how much of the stored history was
  // replayed, instead of repeating every stored trial's line.
  void AnnounceReplay() {
    if (replay_announced_) return;
    replay_announced_ = true;
    if (replayed_trials_ == 0 && replayed_evaluations_ == 0) return;
    Report(RunEvent::kStarted, phase_,
           "replayed " + std::to_string(replayed_trials_) + " stored trials and " +
               std::to_string(replayed_evaluations_) + " deep evaluations");
  }

  void ReportTrial(int number, const TrialTally& tally, bool invalid, const std::string& why) {
    const TrialRecord* stored = StoredTrial(number);
    if (stored != nullptr && stored->status != TrialStatus::kPending) {
      ++replayed_trials_;  // stored, and its status write is stored too
      return;
    }
    AnnounceReplay();
    std::ostringstream message;
    message << "trial " << number << ": ";
    if (invalid) {
      message << "invalid update (" << why << ")";
    } else {
      message << tally.successes << "/" << tally.counted << " successes";
    }
    ports_.store.SetRunStatus(name_, RunStatus::kRunning, WallSeconds(), "");
    Report(RunEvent::kTrial, RunPhase::kTraining, message.str());
  }

  bool DriveBayesian() {
    const UpdateSpace space(base_, settings_.update);
    OptimizerOptions options;
    options.budget = settings_.max_trials();
    options.strategy = settings_.strategy;
    options.recommendation.cost_scale = 1.0;
    options.recommendation.episodes_per_trial = settings_.episodes_per_trial;
    options.recommendation.confidence = settings_.recommendation_confidence;
    options.recommendation.prior_strength = settings_.recommendation_prior_strength;
    Optimizer optimizer(SearchSpace::FromUpdateSpace(space), options,
                        OptimizerSeed(settings_.seed));
    int evaluation = 1;
    int complete = 0;
    // An update space where nearly everything is invalid would otherwise
    // loop without spending the episode budget.
    const int max_invalid = 10 * settings_.max_trials() + 100;
    int invalid = 0;
    for (int number = 0; complete < settings_.max_trials(); ++number) {
      if (TargetReached() || ports_.stop.requested()) return TargetReached();
      const auto begin = ports_.clock.Monotonic();
      const Proposal proposal = optimizer.Ask();
      UpdateResult updated = space.Apply(proposal.x);
      optimizer_seconds_ += (ports_.clock.Monotonic() - begin).count();
      if (!updated.valid()) {
        StoreNewTrial(number, proposal.x, TrialStatus::kInvalid, updated.invalid_reason);
        optimizer.TellFailed(proposal.id);
        ++trials_;
        ReportTrial(number, {}, true, updated.invalid_reason);
        if (++invalid > max_invalid) {
          throw InvalidArgument("run '" + name_ + "': " + std::to_string(invalid) +
                                " invalid updates; the update space's bounds are too wide");
        }
        continue;
      }
      StoreNewTrial(number, proposal.x, TrialStatus::kPending, "");
      TrialTally tally;
      if (!RunTrial(number, *updated.gmm, false, &tally)) return false;
      ++complete;
      const auto tell_begin = ports_.clock.Monotonic();
      const TellResult told =
          tally.counted > 0
              ? optimizer.Tell(proposal.id,
                               1.0 - static_cast<double>(tally.successes) / tally.counted)
              : optimizer.TellFailed(proposal.id);
      optimizer_seconds_ += (ports_.clock.Monotonic() - tell_begin).count();
      ReportTrial(number, tally, false, "");
      if (told.recommendation_changed) {
        const UpdateResult incumbent = space.Apply(told.recommendation.x);
        if (!incumbent.valid()) Mismatch("the recommendation is an invalid update");
        if (!EnsureEvaluation(evaluation++, number, told.recommendation.x, *incumbent.gmm)) {
          return false;
        }
      }
    }
    return true;
  }

  bool DriveOnline() {
    Gmm model = base_;
    int evaluation = 1;
    for (int number = 0; number < settings_.max_trials(); ++number) {
      if (TargetReached() || ports_.stop.requested()) return TargetReached();
      StoreNewTrial(number, Eigen::VectorXd(), TrialStatus::kPending, ModelNote(model));
      TrialTally tally;
      if (!RunTrial(number, model, true, &tally)) return false;
      ReportTrial(number, tally, false, "");
      // Refit on the demonstrations and every successful rollout so far. A
      // refit that fails numerically keeps the current model.
      const auto begin = ports_.clock.Monotonic();
      if (std::optional<Gmm> refit =
              RefitOnline(settings_, base_.state_dim(), demos_, rollouts_, number)) {
        model = std::move(*refit);
      }
      optimizer_seconds_ += (ports_.clock.Monotonic() - begin).count();
      const bool last = number + 1 == settings_.max_trials();
      if ((number + 1) % settings_.online_eval_interval == 0 || last) {
        if (!EnsureEvaluation(evaluation++, number, Eigen::VectorXd(), model)) return false;
      }
    }
    return true;
  }

  OptimizeOutcome Stop(bool finished) {
    outcome_.ending = finished ? RunEnding::kFinished : RunEnding::kInterrupted;
    outcome_.trials = stored_trials_;
    outcome_.training_episodes = training_episodes_;
    outcome_.wall_seconds = WallSeconds();
    outcome_.call_seconds = (ports_.clock.Monotonic() - start_).count();
    outcome_.optimizer_seconds = optimizer_seconds_;
    if (finished) {
      outcome_.message = TargetReached() ? "target reached" : "training-episode budget spent";
    } else {
      outcome_.message = "interrupted by a stop request";
    }
    ports_.store.SetRunStatus(name_, finished ? RunStatus::kFinished : RunStatus::kInterrupted,
                              outcome_.wall_seconds, finished ? "" : outcome_.message);
    Report(RunEvent::kStopped, RunPhase::kStopped, outcome_.message);
    return outcome_;
  }

  void Report(RunEvent event, RunPhase phase, const std::string& message) {
    RunProgress progress;
    progress.event = event;
    progress.phase = phase;
    progress.run = name_;
    progress.training_episodes = training_episodes_;
    progress.training_budget = settings_.max_trials() * settings_.episodes_per_trial;
    progress.evaluation_episodes = evaluation_episodes_;
    progress.evaluation_size = evaluation_size_;
    progress.trials = trials_;
    progress.trial_success = last_trial_success_;
    progress.base_success =
        outcome_.base ? Rate(outcome_.base->successes, outcome_.base->episodes) : std::nan("");
    progress.incumbent_success =
        outcome_.incumbent ? Rate(outcome_.incumbent->successes, outcome_.incumbent->episodes)
                           : progress.base_success;
    progress.elapsed = ports_.clock.Monotonic() - start_;
    progress.earlier = std::chrono::duration<double>(earlier_seconds_);
    progress.message = message;
    ports_.progress.Report(progress);
  }

  const OptimizePorts& ports_;
  std::string name_;
  OptimizeSettings settings_;
  Gmm base_;
  const std::vector<Demonstration>& demos_;
  RunHistory history_;
  std::map<EpisodeKey, EpisodeRecord> episodes_;
  double earlier_seconds_ = 0.0;
  std::chrono::duration<double> start_;
  std::vector<std::unique_ptr<Environment>> environments_;
  std::vector<Demonstration> rollouts_;
  OptimizeOutcome outcome_;
  RunPhase phase_ = RunPhase::kBaseEvaluation;
  int training_episodes_ = 0;
  int evaluation_episodes_ = 0;
  int evaluation_size_ = 0;
  int trials_ = 0;
  // Trials in the store, pending ones included (what `bopt-gmm runs` counts).
  int stored_trials_ = 0;
  int replayed_trials_ = 0;
  int replayed_evaluations_ = 0;
  bool replay_announced_ = false;
  double last_trial_success_ = std::nan("");
  double optimizer_seconds_ = 0.0;
};

}  // namespace

std::string DemonstrationFingerprint(const std::vector<Demonstration>& demonstrations) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const Demonstration& demo : demonstrations) {
    Fnv(hash, demo.times.data(), demo.times.size());
    Fnv(hash, demo.positions.data(), demo.positions.size());
    if (demo.velocities) Fnv(hash, demo.velocities->data(), demo.velocities->size());
  }
  std::ostringstream out;
  out << std::hex << hash;
  return out.str();
}

OptimizeOutcome OptimizeRun::Run(const OptimizeRequest& request) {
  std::string error;
  if (!IsValidRunName(request.run)) {
    throw InvalidArgument("run name '" + request.run +
                          "' is invalid (1-64 characters of A-Z a-z 0-9 _ . -)");
  }
  if (!request.settings.IsValid(&error)) throw InvalidArgument("optimise settings: " + error);
  if (!request.base_policy) throw InvalidArgument("optimise: no base policy given");
  const Gmm& base_policy = *request.base_policy;
  if (base_policy.state_dim() != 3) {
    throw InvalidArgument("the base policy's state dimension is " +
                          std::to_string(base_policy.state_dim()) + ", the tasks need 3");
  }
  RunConfiguration extra = request.extra;
  const bool online = request.settings.method == OptimizationMethod::kOnlineGmm;
  if (online) {
    if (request.demonstrations.empty()) {
      throw InvalidArgument("the online-gmm baseline needs the demonstrations it refits on");
    }
    extra.emplace_back(kFingerprintKey, DemonstrationFingerprint(request.demonstrations));
  }
  const RunConfiguration configuration = ToConfiguration(request.settings, extra);
  // Validate the update space before anything is stored.
  if (!online) (void)UpdateSpace(base_policy, request.settings.update);

  std::optional<RunRecord> record = ports_.store.FindRun(request.run);
  const bool resumed = record.has_value();
  if (!record && ports_.stop.requested()) {
    // Stopped while the caller prepared the run (e.g. recording demos):
    // store nothing rather than a run that never started.
    OptimizeOutcome outcome;
    outcome.ending = RunEnding::kInterrupted;
    outcome.run = request.run;
    outcome.message = "stopped before the run started; nothing was stored";
    return outcome;
  }
  if (!record) {
    RunDefinition definition;
    definition.name = request.run;
    definition.seed = request.settings.seed;
    definition.kind = ToString(request.settings.method);
    definition.configuration = configuration;
    definition.base_policy = base_policy;
    definition.software_version = request.software_version;
    definition.created_utc = ports_.clock.UtcTimestamp();
    ports_.store.CreateRun(definition);
    record = ports_.store.FindRun(request.run);
    if (!record) {
      throw TrialStoreError(TrialStoreError::Kind::kIo,
                            ports_.store.Describe() + ": run '" + request.run +
                                "' was created but cannot be read back");
    }
  } else {
    std::string difference = DescribeDifference(record->definition.configuration, configuration);
    if (!record->definition.base_policy ||
        !BitEqual(*record->definition.base_policy, base_policy)) {
      difference += "  base policy: the stored one differs from the requested one\n";
    }
    if (!difference.empty()) {
      throw RunMismatchError("run '" + request.run + "' exists in " + ports_.store.Describe() +
                             " with another configuration:\n" + difference +
                             "Resume it with `bopt-gmm resume`, or choose another --run name.");
    }
  }
  return Continue(*record, request.demonstrations, resumed);
}

OptimizeOutcome OptimizeRun::Resume(const std::string& run,
                                    const std::vector<Demonstration>& demonstrations) {
  const std::optional<RunRecord> record = ports_.store.FindRun(run);
  if (!record) {
    std::string known;
    for (const RunRecord& other : ports_.store.ListRuns()) {
      known += (known.empty() ? "" : ", ") + other.definition.name;
    }
    throw TrialStoreError(TrialStoreError::Kind::kNotFound,
                          ports_.store.Describe() + ": no run named '" + run + "' (runs: " +
                              (known.empty() ? "none" : known) + ")");
  }
  const auto fingerprint = ConfigurationValue(record->definition.configuration, kFingerprintKey);
  if (fingerprint && *fingerprint != DemonstrationFingerprint(demonstrations)) {
    throw RunMismatchError("run '" + run +
                           "' refits on demonstrations with fingerprint " + *fingerprint +
                           ", the given ones have " + DemonstrationFingerprint(demonstrations));
  }
  return Continue(*record, demonstrations, true);
}

OptimizeOutcome OptimizeRun::Continue(const RunRecord& record,
                                      const std::vector<Demonstration>& demos, bool resumed) {
  if (record.status == RunStatus::kFinished) {
    OptimizeOutcome outcome;
    outcome.ending = RunEnding::kAlreadyFinished;
    outcome.run = record.definition.name;
    outcome.resumed = true;
    outcome.wall_seconds = record.wall_seconds;
    const RunHistory history = ports_.store.LoadHistory(record.definition.name);
    outcome.trials = static_cast<int>(history.trials.size());
    for (const EpisodeRecord& episode : history.episodes) {
      if (episode.set == EpisodeSet::kTraining) ++outcome.training_episodes;
    }
    for (const EvaluationRecord& evaluation : history.evaluations) {
      if (evaluation.status != EvaluationStatus::kComplete) continue;
      (evaluation.number == 0 ? outcome.base : outcome.incumbent) = evaluation;
    }
    outcome.message = "the run had already finished";
    return outcome;
  }
  const std::unique_ptr<RunLock> lock = ports_.store.LockRun(record.definition.name);
  // Reload under the lock: another process may have written until now.
  const std::optional<RunRecord> current = ports_.store.FindRun(record.definition.name);
  if (!current) {
    throw TrialStoreError(TrialStoreError::Kind::kNotFound,
                          ports_.store.Describe() + ": run '" + record.definition.name +
                              "' disappeared");
  }
  if (current->status == RunStatus::kFinished) return Continue(*current, demos, resumed);
  if (!current->definition.base_policy) {
    throw TrialStoreError(TrialStoreError::Kind::kCorrupt,
                          ports_.store.Describe() + ": run '" + record.definition.name +
                              "' has no base policy");
  }
  Driver driver(ports_, *current, ports_.store.LoadHistory(current->definition.name), demos,
                resumed);
  return driver.Drive();
}

int IncumbentEvaluation(const RunHistory& history) {
  int incumbent = 0;
  for (const EvaluationRecord& evaluation : history.evaluations) {
    if (evaluation.status == EvaluationStatus::kComplete) incumbent = evaluation.number;
  }
  return incumbent;
}

Gmm PolicyOfEvaluation(const RunHistory& history, int number,
                       const std::vector<Demonstration>& demonstrations,
                       std::chrono::duration<double> control_period) {
  const RunDefinition& run = history.run.definition;
  if (!run.base_policy) {
    throw InvalidArgument("run '" + run.name + "' has no base policy");
  }
  const EvaluationRecord* evaluation = nullptr;
  for (const EvaluationRecord& candidate : history.evaluations) {
    if (candidate.number == number) evaluation = &candidate;
  }
  if (evaluation == nullptr) {
    throw InvalidArgument("run '" + run.name + "' has no deep evaluation " +
                          std::to_string(number) + " (it has " +
                          std::to_string(history.evaluations.size()) + ")");
  }
  if (evaluation->trial < 0) return *run.base_policy;
  const OptimizeSettings settings = SettingsFromConfiguration(run.configuration);
  if (settings.method == OptimizationMethod::kBayesian) {
    UpdateResult updated = UpdateSpace(*run.base_policy, settings.update).Apply(evaluation->update);
    if (!updated.valid()) {
      throw InvalidArgument("run '" + run.name + "' evaluation " + std::to_string(number) +
                            ": the stored update is invalid: " + updated.invalid_reason);
    }
    return std::move(*updated.gmm);
  }
  const auto fingerprint = ConfigurationValue(run.configuration, kFingerprintKey);
  if (fingerprint && *fingerprint != DemonstrationFingerprint(demonstrations)) {
    throw RunMismatchError("run '" + run.name + "' refits on demonstrations with fingerprint " +
                           *fingerprint + ", the given ones have " +
                           DemonstrationFingerprint(demonstrations));
  }
  // Replay the batches: each rollout's velocities come from the model that
  // ran it, and a failed refit keeps the previous model, as in the run.
  const double period = control_period.count();
  Gmm model = *run.base_policy;
  std::vector<Demonstration> rollouts;
  std::size_t next = 0;
  for (int batch = 0; batch <= evaluation->trial; ++batch) {
    std::vector<const EpisodeRecord*> episodes;
    for (; next < history.episodes.size(); ++next) {
      const EpisodeRecord& episode = history.episodes[next];
      if (episode.set != EpisodeSet::kTraining || episode.owner > batch) break;
      episodes.push_back(&episode);
    }
    AppendRollouts(episodes, model, period, &rollouts);
    if (std::optional<Gmm> refit =
            RefitOnline(settings, run.base_policy->state_dim(), demonstrations, rollouts, batch)) {
      model = std::move(*refit);
    }
  }
  return model;
}

}  // namespace boptgmm
