#include "run_replay.h"

#include <utility>

#include "boptgmm/application/optimize_run.h"
#include "boptgmm/domain/bits.h"

namespace boptgmm {

RunReplay::RunReplay(std::string run, std::string where, RunHistory history)
    : run_(std::move(run)),
      where_(std::move(where)),
      trials_(std::move(history.trials)),
      evaluations_(std::move(history.evaluations)),
      stored_trials_(static_cast<int>(trials_.size())) {
  for (EpisodeRecord& episode : history.episodes) Remember(std::move(episode));
}

const TrialRecord* RunReplay::Trial(int number) const {
  const auto index = static_cast<std::size_t>(number);
  return number >= 0 && index < trials_.size() ? &trials_[index] : nullptr;
}

const EvaluationRecord* RunReplay::Evaluation(int number) const {
  const auto index = static_cast<std::size_t>(number);
  return number >= 0 && index < evaluations_.size() ? &evaluations_[index] : nullptr;
}

const EpisodeRecord* RunReplay::Episode(EpisodeSet set, int owner, int index,
                                        std::uint64_t seed) const {
  const auto it = episodes_.find({set, owner, index});
  if (it == episodes_.end()) return nullptr;
  if (it->second.seed != seed) {
    Mismatch(std::string(ToString(set)) + " episode " + std::to_string(owner) + "/" +
             std::to_string(index) + " has seed " + std::to_string(it->second.seed) +
             ", expected " + std::to_string(seed));
  }
  return &it->second;
}

void RunReplay::Remember(EpisodeRecord episode) {
  if (episode.set == EpisodeSet::kTraining) ++training_episodes_;
  else ++evaluation_episodes_;
  const EpisodeKey key{episode.set, episode.owner, episode.index};
  episodes_.emplace(key, std::move(episode));
}

void RunReplay::CheckTrial(int number, const Eigen::VectorXd& update, bool invalid,
                           const std::string* note) const {
  const TrialRecord* stored = Trial(number);
  if (stored == nullptr) return;
  if (!BitEqual(stored->update, update)) {
    Mismatch("stored trial " + std::to_string(number) +
             " has another update vector than this build proposes");
  }
  if (note != nullptr && stored->message != *note) {
    Mismatch("stored trial " + std::to_string(number) + " ran " + stored->message +
             ", this build runs " + *note);
  }
  if ((stored->status == TrialStatus::kInvalid) != invalid) {
    Mismatch("stored trial " + std::to_string(number) + " is " +
             std::string(ToString(stored->status)) + ", this build finds it " +
             (invalid ? "invalid" : "valid"));
  }
}

void RunReplay::CheckEvaluation(int number, int trial, const Eigen::VectorXd& update) const {
  const EvaluationRecord* stored = Evaluation(number);
  if (stored == nullptr) return;
  if (stored->trial != trial || !BitEqual(stored->update, update)) {
    Mismatch("stored evaluation " + std::to_string(number) + " is of trial " +
             std::to_string(stored->trial) + ", this build evaluates trial " +
             std::to_string(trial) + " there");
  }
}

int RunReplay::TrainingEpisodesBefore(int trial) const {
  int count = 0;
  for (const auto& [key, record] : episodes_) {
    if (std::get<0>(key) == EpisodeSet::kTraining && std::get<1>(key) < trial) ++count;
  }
  return count;
}

void RunReplay::Mismatch(const std::string& what) const {
  throw RunMismatchError("run '" + run_ + "' in " + where_ + ": " + what +
                         "; it was probably written by another bopt-gmm version, so it cannot "
                         "be continued bit-identically (start a new run)");
}

}  // namespace boptgmm
