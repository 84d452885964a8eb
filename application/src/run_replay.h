#pragma once
// The replay cursor: a run's stored history, indexed for the run driver,
// which checks each step it is about to perform against the stored one and
// takes stored outcomes as they are.

#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/application/ports/trial_store.h"

namespace boptgmm {

class RunReplay {
 public:
  // `where` names the store in messages (TrialStore::Describe()).
  RunReplay(std::string run, std::string where, RunHistory history);

  // The stored trial / evaluation of that number, or null.
  const TrialRecord* Trial(int number) const;
  const EvaluationRecord* Evaluation(int number) const;
  // The stored episode, or null. @throws RunMismatchError when it is stored
  // with another seed than `seed`.
  const EpisodeRecord* Episode(EpisodeSet set, int owner, int index, std::uint64_t seed) const;
  // Keeps an episode just stored, so later steps see it as stored.
  void Remember(EpisodeRecord episode);
  // Counts a trial just stored.
  void RememberTrial() { ++stored_trials_; }

  // Checks a step against the stored one (a no-op when it is not stored).
  // @throws RunMismatchError on any difference.
  void CheckTrial(int number, const Eigen::VectorXd& update, bool invalid,
                  const std::string* note) const;
  void CheckEvaluation(int number, int trial, const Eigen::VectorXd& update) const;

  // Training episodes stored for trials before `trial`: the learning curve's
  // x at an evaluation started after trial − 1, independent of timing.
  int TrainingEpisodesBefore(int trial) const;

  int training_episodes() const { return training_episodes_; }
  int evaluation_episodes() const { return evaluation_episodes_; }
  // Trials in the store, pending ones included (what `bopt-gmm runs` counts).
  int stored_trials() const { return stored_trials_; }

  // @throws RunMismatchError: `what` differs from what this build computes.
  [[noreturn]] void Mismatch(const std::string& what) const;

 private:
  using EpisodeKey = std::tuple<EpisodeSet, int, int>;

  std::string run_;
  std::string where_;
  std::vector<TrialRecord> trials_;
  std::vector<EvaluationRecord> evaluations_;
  std::map<EpisodeKey, EpisodeRecord> episodes_;
  int training_episodes_ = 0;
  int evaluation_episodes_ = 0;
  int stored_trials_ = 0;
};

}  // namespace boptgmm
